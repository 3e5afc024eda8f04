# Conda environment equivalent to the README's virtual environment (for --use-conda).
channels: [conda-forge]
dependencies:
  - python=3.11
  - pip
  - pip:
      - -e ../..
