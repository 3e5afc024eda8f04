# Multi-objective optimisation (Section 5.2): NSGA-II on [x_f, lambda_max], Fig. 12, Table 7.
NSGA = plain(config["nsga2"])


rule nsga2:
    input:
        reference=REFERENCE,
        center=(
            [f"{RESULTS}/optimisation/{NSGA['center_case']}/optimum.json"]
            if NSGA["center_case"]
            else []
        ),
        baseline=BASELINE_CRITERIA,
    output:
        front=f"{RESULTS}/pareto/front.parquet",
        evaluations=f"{RESULTS}/pareto/evaluations.parquet",
        table7=f"{RESULTS}/pareto/table7.csv",
        hypervolume=f"{RESULTS}/pareto/hypervolume.csv",
    log:
        f"{RESULTS}/logs/nsga2.log",
    benchmark:
        f"{RESULTS}/benchmarks/nsga2.tsv"
    # first when ready: the chain to the uncertain stage (validation, optimise, nsga2, robust)
    priority: 10
    conda:
        ENV
    threads: SET_THREADS
    resources:
        mem_mb=700,
        runtime=14,
    params:
        nsga2=NSGA,
        references=OPT["references"],
        penalty=OPT["penalty"],
        model=MODEL,
        criteria=CRITERIA,
    script:
        "../scripts/nsga2.py"


rule fig12:
    input:
        reference=REFERENCE,
        front=rules.nsga2.output.front,
        hypervolume=rules.nsga2.output.hypervolume,
        optima=expand(f"{RESULTS}/optimisation/{{case}}/optimum.json", case=CASES),
        baseline=BASELINE_CRITERIA,
    output:
        figure=report(
            f"{RESULTS}/pareto/fig12.png",
            caption="../report/figure.rst",
            category="Optimisation",
        ),
        hypervolume=f"{RESULTS}/pareto/hypervolume.png",
    log:
        f"{RESULTS}/logs/fig12.log",
    benchmark:
        f"{RESULTS}/benchmarks/fig12.tsv"
    conda:
        ENV
    resources:
        mem_mb=600,
        runtime=5,
    params:
        cases=CASES,
    script:
        "../scripts/fig12.py"


# both optimisation sections
rule optimisation:
    input:
        rules.optima.output,
        rules.fig12.output,
        rules.nsga2.output,
