ROB = plain(config["robustness"])


rule robustness:
    input:
        reference=REFERENCE,
        optima=expand(f"{RESULTS}/optimisation/{{case}}/optimum.json", case=CASES),
        front=rules.nsga2.output.front,
        baseline=BASELINE_CRITERIA,
    output:
        grid=f"{RESULTS}/robustness/grid.parquet",
        series=f"{RESULTS}/robustness/series.parquet",
        heatmap_csv=f"{RESULTS}/robustness/heatmap.csv",
        heatmap=report(
            f"{RESULTS}/robustness/heatmap.png",
            caption="../report/figure.rst",
            category="Robustness",
        ),
        fig9=report(
            f"{RESULTS}/robustness/fig9.png",
            caption="../report/figure.rst",
            category="Robustness",
        ),
        fig10=report(
            f"{RESULTS}/robustness/fig10.png",
            caption="../report/figure.rst",
            category="Robustness",
        ),
    log:
        f"{RESULTS}/logs/robustness.log",
    benchmark:
        f"{RESULTS}/benchmarks/robustness.tsv"
    conda:
        ENV
    threads: workflow.cores
    resources:
        mem_mb=900,
        runtime=5,
    params:
        robustness=ROB,
        cases=CASES,
        references=OPT["references"],
        model=MODEL,
        criteria=CRITERIA,
    script:
        "../scripts/robustness.py"
