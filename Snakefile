# gearwalk: the gear-walk suppression study, end to end. See README.md.
configfile: "config/config.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/validation.smk"
include: "workflow/rules/doe.smk"


rule all:
    default_target: True
    input:
        rules.validation.output,
        rules.calibrate.output,
        rules.sensitivity.output,
