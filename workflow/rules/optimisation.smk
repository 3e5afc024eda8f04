OPT = plain(config["optimisation"])
OPT_SETTINGS = {k: v for k, v in OPT.items() if k != "cases"}
CASES = list(OPT["cases"])
NSGA = plain(config["nsga2"])
BASELINE_CRITERIA = f"{RESULTS}/validation/criteria.json"


rule optimise:
    input:
        baseline=BASELINE_CRITERIA,
    output:
        history=f"{RESULTS}/optimisation/{{case}}/history.parquet",
        optimum=f"{RESULTS}/optimisation/{{case}}/optimum.json",
        table=f"{RESULTS}/optimisation/{{case}}/table.csv",
    params:
        case=lambda wc: OPT["cases"][wc.case],
        settings=OPT_SETTINGS,
        model=MODEL,
        criteria=CRITERIA,
    wildcard_constraints:
        case="|".join(CASES),
    threads: workflow.cores
    resources:
        mem_mb=600,
        runtime=3,
    log:
        f"{RESULTS}/logs/optimise_{{case}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/optimise_{{case}}.tsv"
    conda:
        ENV
    script:
        "../scripts/optimise.py"


rule fig8:
    input:
        optima=expand(f"{RESULTS}/optimisation/{{case}}/optimum.json", case=CASES),
        baseline=BASELINE_CRITERIA,
    output:
        series=f"{RESULTS}/optimisation/series.parquet",
        tables=f"{RESULTS}/optimisation/tables4_6.csv",
        figure=report(f"{RESULTS}/optimisation/fig8.png", caption="../report/figure.rst", category="Optimisation"),
    params:
        cases=CASES,
        model=MODEL,
    resources:
        mem_mb=500,
        runtime=1,
    log:
        f"{RESULTS}/logs/fig8.log",
    benchmark:
        f"{RESULTS}/benchmarks/fig8.tsv"
    conda:
        ENV
    script:
        "../scripts/fig8.py"


rule nsga2:
    input:
        feedforward=f"{RESULTS}/optimisation/feedforward/optimum.json",
        baseline=BASELINE_CRITERIA,
    output:
        front=f"{RESULTS}/pareto/front.parquet",
        evaluations=f"{RESULTS}/pareto/evaluations.parquet",
        table7=f"{RESULTS}/pareto/table7.csv",
        hypervolume=f"{RESULTS}/pareto/hypervolume.csv",
    params:
        nsga2=NSGA,
        references=OPT["references"],
        penalty=OPT["penalty"],
        model=MODEL,
        criteria=CRITERIA,
        checkpoint=f"{RESULTS}/pareto/checkpoint.pkl",
    threads: workflow.cores
    resources:
        mem_mb=600,
        runtime=6,
    log:
        f"{RESULTS}/logs/nsga2.log",
    benchmark:
        f"{RESULTS}/benchmarks/nsga2.tsv"
    conda:
        ENV
    script:
        "../scripts/nsga2.py"


rule fig12:
    input:
        front=rules.nsga2.output.front,
        hypervolume=rules.nsga2.output.hypervolume,
        optima=expand(f"{RESULTS}/optimisation/{{case}}/optimum.json", case=CASES),
        baseline=BASELINE_CRITERIA,
    output:
        figure=report(f"{RESULTS}/pareto/fig12.png", caption="../report/figure.rst", category="Optimisation"),
        hypervolume=f"{RESULTS}/pareto/hypervolume.png",
    params:
        cases=CASES,
    resources:
        mem_mb=400,
        runtime=1,
    log:
        f"{RESULTS}/logs/fig12.log",
    benchmark:
        f"{RESULTS}/benchmarks/fig12.tsv"
    conda:
        ENV
    script:
        "../scripts/fig12.py"


rule optimisation:
    input:
        rules.fig8.output,
        rules.fig12.output,
        rules.nsga2.output,
