# Design under model uncertainty (beyond the paper): every candidate on every admissible
# calibration of the identification's ensemble x every runway and sink speed.
UNCERTAIN = plain(config["uncertain"])


rule uncertain:
    input:
        members=rules.identify_members.output.models,
        nominal_optimum=f"{RESULTS}/optimisation/{UNCERTAIN['case']}/optimum.json",
        robust_front=rules.robust.output.front,
    output:
        optimum=f"{RESULTS}/uncertain/optimum.json",
        front=f"{RESULTS}/uncertain/front.parquet",
        evaluations=f"{RESULTS}/uncertain/evaluations.parquet",
        picks=f"{RESULTS}/uncertain/picks.csv",
        price=f"{RESULTS}/uncertain/price.csv",
        figure=report(
            f"{RESULTS}/uncertain/uncertain.png",
            caption="../report/figure.rst",
            category="Design under uncertainty",
        ),
    log:
        f"{RESULTS}/logs/uncertain.log",
    benchmark:
        f"{RESULTS}/benchmarks/uncertain.tsv"
    conda:
        ENV
    threads: workflow.cores
    resources:
        mem_mb=800,
        runtime=14,
    params:
        uncertain=UNCERTAIN,
        variables=plain(config["optimisation"]["cases"][UNCERTAIN["case"]]["variables"]),
        model=MODEL,
        criteria=CRITERIA,
    script:
        "../scripts/uncertain.py"
