rule validation:
    input:
        reference=REFERENCE,
    output:
        series=f"{RESULTS}/validation/baseline.parquet",
        table2=f"{RESULTS}/validation/table2.csv",
        criteria=f"{RESULTS}/validation/criteria.json",
        fig4=report(
            f"{RESULTS}/validation/fig4.png",
            caption="../report/figure.rst",
            category="Validation",
        ),
        fig6=report(
            f"{RESULTS}/validation/fig6.png",
            caption="../report/figure.rst",
            category="Validation",
        ),
    log:
        f"{RESULTS}/logs/validation.log",
    benchmark:
        f"{RESULTS}/benchmarks/validation.tsv"
    # first when ready: the chain to the uncertain stage (validation, optimise, nsga2, robust)
    priority: 10
    conda:
        ENV
    resources:
        mem_mb=800,
        runtime=6,
    params:
        model=MODEL,
        criteria=CRITERIA,
    script:
        "../scripts/validation.py"
