# Sensitivity (Section 4.2): regression contributions of Table 3 from the DOE responses.


rule sensitivity:
    input:
        reference=REFERENCE,
        responses=rules.doe.output.responses,
    output:
        table=f"{RESULTS}/sensitivity/contributions.csv",
        long=f"{RESULTS}/sensitivity/contributions_long.csv",
        fits=f"{RESULTS}/sensitivity/fits.csv",
        summary=f"{RESULTS}/sensitivity/summary.json",
        figure=report(
            f"{RESULTS}/sensitivity/pareto_of_effects.png",
            caption="../report/figure.rst",
            category="Sensitivity",
        ),
    log:
        f"{RESULTS}/logs/sensitivity.log",
    benchmark:
        f"{RESULTS}/benchmarks/sensitivity.tsv"
    conda:
        ENV
    resources:
        mem_mb=700,
        runtime=5,
    params:
        settings=plain(config["sensitivity"]),  # the ranges travel in responses.parquet
    script:
        "../scripts/sensitivity.py"
