# Snakemake profile for a SLURM cluster: `snakemake --profile workflow/profiles/slurm`.
# Needs snakemake-executor-plugin-slurm (installed with the package). Set your account and
# partition below (or with --default-resources on the command line).
executor: slurm
jobs: 100
latency-wait: 60
retries: 1
rerun-incomplete: true
printshellcmds: false
# cluster-size study settings, merged over config/config.yaml: more DOE chunks
configfile:
  - config/config.yaml
  - workflow/profiles/slurm/cluster.yaml
default-resources:
  slurm_account: "your_account"
  slurm_partition: "your_partition"
  mem_mb: 500
  runtime: 5
# threads per job on a node (the local default uses the machine's cores)
set-threads:
  identify_form: 8
  identify_ensemble: 8
  identify: 4
  doe_chunk: 4
  gsa_chunk: 4
  optimise: 8
  nsga2: 16
  robust: 16
  robustness: 8
# from the local benchmarks (results/benchmarks): peak RSS 150-450 MB per job; the longest jobs
# NSGA-II (53 s on 2 cores), robust (44 s) and the identification's ensemble (41 s)
set-resources:
  identify_form:
    mem_mb: 1000
    runtime: 10
  identify_ensemble:
    mem_mb: 1000
    runtime: 15
  doe_chunk:
    mem_mb: 500
    runtime: 5
  gsa_chunk:
    mem_mb: 500
    runtime: 5
  optimise:
    mem_mb: 1000
    runtime: 10
  nsga2:
    mem_mb: 1500
    runtime: 15
  robust:
    mem_mb: 1500
    runtime: 20
  robustness:
    mem_mb: 1000
    runtime: 10
