# Conda environment for --use-conda on cluster nodes, pinned to the versions the study was
# run and tested with (the README's virtual environment). The package itself comes from the
# checkout (pip -e), so the nodes run the same source as the submitting host.
channels: [conda-forge, nodefaults]
dependencies:
  - python=3.11
  - numpy=2.4.6
  - scipy=1.17.1
  - pandas=3.1.2
  - pyarrow=26.0.1
  - matplotlib=3.11.2
  - numba=0.68.1
  - jinja2=3.1.6
  - pip
  - pip:
      - pymoo==0.6.2
      - -e ../..
