# gearwalk: the gear-walk suppression study, end to end. See README.md.
configfile: "config/config.yaml"


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/validation.smk"
include: "workflow/rules/identification.smk"
include: "workflow/rules/doe.smk"
include: "workflow/rules/sensitivity.smk"
include: "workflow/rules/gsa.smk"
include: "workflow/rules/optimisation.smk"
include: "workflow/rules/pareto.smk"
include: "workflow/rules/robustness.smk"
include: "workflow/rules/robust.smk"
include: "workflow/rules/uncertain.smk"
include: "workflow/rules/report.smk"


# every stage's primary outputs, so that a missing one is always rebuilt (not only the
# last files of each chain)
rule all:
    default_target: True
    input:
        rules.validation.output,
        expand(rules.identify_form.output, form=FORMS),
        rules.identify_tradeoff.output if TRADEOFF else [],
        rules.identify_members.output,
        rules.identify_ensemble.output,
        rules.identify.output,
        rules.doe_sample.output,
        expand(rules.doe_chunk.output, chunk=CHUNKS),
        rules.doe.output,
        rules.sensitivity.output,
        rules.gsa_sample.output,
        expand(rules.gsa_chunk.output, chunk=GSA_CHUNKS),
        rules.gsa_gather.output,
        rules.gsa.output,
        expand(rules.optimise.output, case=CASES),
        rules.optima.output,
        rules.nsga2.output,
        rules.fig12.output,
        rules.robustness.output,
        rules.robust.output,
        rules.uncertain.output,
        rules.report.output,


# the start check of the results (every rule is known by now)
include: "workflow/rules/checks.smk"
