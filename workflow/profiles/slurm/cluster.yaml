# Study settings for a cluster run, merged over config/config.yaml by the slurm profile:
# more, smaller DOE jobs spread over nodes.
doe:
  chunks: 25
gsa:
  chunks: 16
