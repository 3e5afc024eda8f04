# Single-objective optimisation (Section 5.1): the three cases, Tables 4-6 and Fig. 8.
OPT = plain(config["optimisation"])
OPT_SETTINGS = {k: v for k, v in OPT.items() if k not in ("cases", "paper_optimiser")}
PAPER_OPT = OPT["paper_optimiser"]
CASES = list(OPT["cases"])
BASELINE_CRITERIA = f"{RESULTS}/validation/criteria.json"


rule optimise:
    input:
        reference=REFERENCE,
        baseline=BASELINE_CRITERIA,
    output:
        history=f"{RESULTS}/optimisation/{{case}}/history.parquet",
        optimum=f"{RESULTS}/optimisation/{{case}}/optimum.json",
        table=f"{RESULTS}/optimisation/{{case}}/table.csv",
    log:
        f"{RESULTS}/logs/optimise_{{case}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/optimise_{{case}}.tsv"
    wildcard_constraints:
        case="|".join(CASES),
    # first when ready: the chain to the uncertain stage (validation, optimise, nsga2, robust)
    priority: 10
    conda:
        ENV
    threads: SET_THREADS
    resources:
        mem_mb=700,
        runtime=6,
    params:
        case=lambda wc: OPT["cases"][wc.case],
        settings=OPT_SETTINGS,
        model=MODEL,
        criteria=CRITERIA,
    script:
        "../scripts/optimise.py"


# the paper's optimiser beside ours: MATLAB's patternsearch then fminsearch, emulated
rule optimise_paper:
    input:
        reference=REFERENCE,
        baseline=BASELINE_CRITERIA,
    output:
        history=f"{RESULTS}/optimisation/{{case}}/paper_history.parquet",
        optimum=f"{RESULTS}/optimisation/{{case}}/paper_optimiser.json",
    log:
        f"{RESULTS}/logs/optimise_paper_{{case}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/optimise_paper_{{case}}.tsv"
    wildcard_constraints:
        case="|".join(CASES),
    conda:
        ENV
    threads: SET_THREADS
    resources:
        mem_mb=700,
        runtime=6,
    params:
        case=lambda wc: OPT["cases"][wc.case],
        paper=PAPER_OPT,
        references=OPT["references"],
        model=MODEL,
        criteria=CRITERIA,
    script:
        "../scripts/optimise_paper.py"


rule optima:
    input:
        reference=REFERENCE,
        optima=expand(f"{RESULTS}/optimisation/{{case}}/optimum.json", case=CASES),
        paper=expand(
            f"{RESULTS}/optimisation/{{case}}/paper_optimiser.json", case=CASES
        ),
        baseline=BASELINE_CRITERIA,
    output:
        series=f"{RESULTS}/optimisation/series.parquet",
        tables=f"{RESULTS}/optimisation/tables4_6.csv",
        figure=report(
            f"{RESULTS}/optimisation/fig8.png",
            caption="../report/figure.rst",
            category="Optimisation",
        ),
    log:
        f"{RESULTS}/logs/optima.log",
    benchmark:
        f"{RESULTS}/benchmarks/optima.tsv"
    conda:
        ENV
    resources:
        mem_mb=800,
        runtime=5,
    params:
        cases=CASES,
        model=MODEL,
    script:
        "../scripts/optima.py"


# each case a target of its own: snakemake optimise_<case>
for _case in CASES:

    rule:
        name:
            f"optimise_{_case}"
        input:
            expand(rules.optimise.output, case=_case),
            expand(rules.optimise_paper.output, case=_case),
