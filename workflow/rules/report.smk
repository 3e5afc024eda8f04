# every stage's benchmark (the report's stage-time table)
BENCHMARKS = [
    f"{RESULTS}/benchmarks/{name}.tsv"
    for name in [
        "validation",
        *[f"identify_form_{f}" for f in FORMS],
        *(["identify_tradeoff"] if TRADEOFF else []),
        "identify_ensemble",
        "identify",
        "doe_sample",
        *[f"doe_chunk_{i}" for i in CHUNKS],
        "doe",
        "sensitivity",
        "gsa_sample",
        *[f"gsa_chunk_{i}" for i in GSA_CHUNKS],
        "gsa_gather",
        "gsa",
        *[f"optimise_{c}" for c in CASES],
        *[f"optimise_paper_{c}" for c in CASES],
        "optima",
        "nsga2",
        "fig12",
        "robustness",
        "robust",
        "uncertain",
    ]
]


rule report:
    input:
        reference=REFERENCE,
        benchmarks=BENCHMARKS,
        table2=rules.validation.output.table2,
        baseline=rules.validation.output.criteria,
        fig4=rules.validation.output.fig4,
        fig6=rules.validation.output.fig6,
        ident_ranking=rules.identify.output.ranking,
        ident_summary=rules.identify.output.summary,
        ident_study=rules.identify.output.study,
        ident_trend=rules.identify.output.trend,
        ident_groups=rules.identify.output.groups,
        ident_tradeoff=rules.identify_tradeoff.output.table if TRADEOFF else [],
        ident_tradeoff_figure=rules.identify_tradeoff.output.figure if TRADEOFF else [],
        ensemble=rules.identify_ensemble.output.conclusions,
        design=rules.doe_sample.output.design,
        sensitivity_table=rules.sensitivity.output.table,
        sensitivity_long=rules.sensitivity.output.long,
        sensitivity_fits=rules.sensitivity.output.fits,
        sensitivity_summary=rules.sensitivity.output.summary,
        sensitivity_figure=rules.sensitivity.output.figure,
        gsa_agreement=rules.gsa.output.agreement,
        gsa_summary=rules.gsa.output.summary,
        gsa_figure=rules.gsa.output.figure,
        optima=expand(f"{RESULTS}/optimisation/{{case}}/optimum.json", case=CASES),
        paper_optima=expand(
            f"{RESULTS}/optimisation/{{case}}/paper_optimiser.json", case=CASES
        ),
        tables4_6=rules.optima.output.tables,
        fig8=rules.optima.output.figure,
        front=rules.nsga2.output.front,
        table7=rules.nsga2.output.table7,
        fig12=rules.fig12.output.figure,
        hv_figure=rules.fig12.output.hypervolume,
        grid=rules.robustness.output.grid,
        robustness_series=rules.robustness.output.series,
        heatmap=rules.robustness.output.heatmap,
        heatmap_csv=rules.robustness.output.heatmap_csv,
        fig9=rules.robustness.output.fig9,
        fig10=rules.robustness.output.fig10,
        robust_picks=rules.robust.output.picks,
        robust_figure=rules.robust.output.figure,
        uncertain_price=rules.uncertain.output.price,
        uncertain_optimum=rules.uncertain.output.optimum,
        uncertain_figure=rules.uncertain.output.figure,
    output:
        html=report(
            f"{RESULTS}/report/report.html",
            caption="../report/report.rst",
            category="Report",
        ),
        summary=f"{RESULTS}/report/summary.json",
    log:
        f"{RESULTS}/logs/report.log",
    benchmark:
        f"{RESULTS}/benchmarks/report.tsv"
    conda:
        ENV
    resources:
        mem_mb=700,
        runtime=5,
    params:
        config=plain(config),
        paper_config=PAPER_CONFIG,
        cases=CASES,
    script:
        "../scripts/report.py"
