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
  mem_mb: 1000
  runtime: 30
# threads per job on a node (the local default uses the machine's cores)
set-threads:
  calibrate: 8
  doe_chunk: 4
  optimise: 8
  nsga2: 16
  robustness: 8
set-resources:
  calibrate:
    mem_mb: 2000
    runtime: 20
  doe_chunk:
    mem_mb: 1000
    runtime: 10
  optimise:
    mem_mb: 2000
    runtime: 30
  nsga2:
    mem_mb: 4000
    runtime: 60
  robustness:
    mem_mb: 2000
    runtime: 20
