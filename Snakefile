# gearwalk: the gear-walk suppression study, end to end. See README.md.
configfile: "config/config.yaml"


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/validation.smk"
include: "workflow/rules/identification.smk"
include: "workflow/rules/doe.smk"
include: "workflow/rules/sensitivity.smk"
include: "workflow/rules/optimisation.smk"
include: "workflow/rules/pareto.smk"
include: "workflow/rules/robustness.smk"
include: "workflow/rules/report.smk"


rule all:
    default_target: True
    input:
        rules.validation.output,
        rules.identify.output,
        rules.sensitivity.output,
        rules.optima.output,
        rules.fig12.output,
        rules.robustness.output,
        rules.report.output,
