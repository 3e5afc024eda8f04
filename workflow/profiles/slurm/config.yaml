# Snakemake profile for a SLURM cluster: `snakemake --profile workflow/profiles/slurm`
# (docs/cluster.md). Needs snakemake-executor-plugin-slurm (installed with the package) and
# a filesystem shared by the nodes (the project, its .venv, results/, the numba cache).
# Set your account and partition below, or on the command line:
#   --default-resources slurm_account=<account> slurm_partition=<partition>
executor: slurm
jobs: 100
latency-wait: 60
# a job that fails (cancelled, killed with its node, over its time) is submitted once more
retries: 1
rerun-incomplete: true
printshellcmds: false
# cluster-size study settings, merged over config/config.yaml: more DOE and GSA chunks.
# A --configfile on the command line replaces this list (Snakemake does not add to it):
# give --configfile config/config.yaml workflow/profiles/slurm/cluster.yaml <yours>.yaml
configfile:
  - config/config.yaml
  - workflow/profiles/slurm/cluster.yaml
# each rule's memory (mem_mb) and time (runtime) are its own, in workflow/rules/*.smk
# (measured: bench/resources.py); only where the jobs go is set here
default-resources:
  slurm_account: "your_account"
  slurm_partition: "your_partition"
# threads per job on a node, for every rule with more than one (locally they follow
# --cores; here none does). Snakemake still caps them at --cores, which the workflow's
# own profiles/default sets to the cores of the machine Snakemake runs on: on a login node
# with fewer than 16, add --cores 16.
set-threads:
  identify_form: 8
  identify_tradeoff: 8
  identify_members: 8
  identify_ensemble: 8
  identify: 4
  doe_chunk: 4
  gsa_chunk: 4
  optimise: 8
  optimise_paper: 8
  nsga2: 16
  robust: 16
  robustness: 8
  uncertain: 16
