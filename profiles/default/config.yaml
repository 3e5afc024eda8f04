# Snakemake's default profile for this workflow (it looks for profiles/default beside the
# Snakefile): a quieter terminal, so that the stages' own progress lines (with ETAs) show.
# Every job still writes its full log under results/logs/ and `-n` still lists the jobs.
quiet: [rules, host]
# every core of the machine unless --cores says otherwise (so `snakemake identify` runs as
# written)
cores: all
