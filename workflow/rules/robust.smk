# Robust design (issue 13): NSGA-II over every runway and sink speed of the robustness grid.
ROBUST = plain(config["robust"])


rule robust:
    input:
        reference=REFERENCE,
        baseline=BASELINE_CRITERIA,
        nominal=rules.nsga2.output.front,
    output:
        front=f"{RESULTS}/robust/front.parquet",
        evaluations=f"{RESULTS}/robust/evaluations.parquet",
        hypervolume=f"{RESULTS}/robust/hypervolume.csv",
        nominal=f"{RESULTS}/robust/nominal_on_conditions.parquet",
        picks=f"{RESULTS}/robust/picks.csv",
        figure=report(
            f"{RESULTS}/robust/robust.png",
            caption="../report/figure.rst",
            category="Robust design",
        ),
    log:
        f"{RESULTS}/logs/robust.log",
    benchmark:
        f"{RESULTS}/benchmarks/robust.tsv"
    # first when ready: the chain to the uncertain stage (validation, optimise, nsga2, robust)
    priority: 10
    conda:
        ENV
    threads: SET_THREADS
    resources:
        mem_mb=800,
        runtime=12,
    params:
        robust=ROBUST,
        variables=NSGA["variables"],
        runways=ROB["runways"],
        sink_speeds=ROB["sink_speeds"],
        references=OPT["references"],
        penalty=OPT["penalty"],
        model=MODEL,
        criteria=CRITERIA,
    script:
        "../scripts/robust.py"
