# Identification: fit the unpublished parts and choose among model forms by the groups of
# the paper's evidence they meet (A targets, B statements, C Table 3, D Fig. 6).
IDENT = plain(config["identification"])
FORMS = list(IDENT["forms"])
IDENT_DIR = f"{RESULTS}/identification"
TRADEOFF = IDENT.get("tradeoff")


rule identify_form:
    input:
        reference=REFERENCE,
    output:
        result=f"{IDENT_DIR}/forms/{{form}}/result.json",
        residuals=f"{IDENT_DIR}/forms/{{form}}/residuals.csv",
        secondary=f"{IDENT_DIR}/forms/{{form}}/secondary.csv",
        history=f"{IDENT_DIR}/forms/{{form}}/history.parquet",
    log:
        f"{RESULTS}/logs/identify_form_{{form}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/identify_form_{{form}}.tsv"
    wildcard_constraints:
        form="|".join(FORMS),
    # next after the chain to the uncertain stage: the forms and members it also needs
    priority: 5
    conda:
        ENV
    threads: SET_THREADS
    resources:
        mem_mb=800,
        runtime=10,
    params:
        form=lambda wc: IDENT["forms"][wc.form],
        aircraft=AIRCRAFT,
        search=IDENT["search"],
        tolerances=IDENT["tolerances"],
        evidence=IDENT["evidence"],
        criteria=CRITERIA,
    script:
        "../scripts/identify_form.py"


rule identify_tradeoff:
    input:
        reference=REFERENCE,
        result=f"{IDENT_DIR}/forms/{TRADEOFF['form'] if TRADEOFF else 'none'}/result.json",
    output:
        table=f"{IDENT_DIR}/tradeoff.csv",
        figure=report(
            f"{IDENT_DIR}/tradeoff.png",
            caption="../report/figure.rst",
            category="Identification",
        ),
    log:
        f"{RESULTS}/logs/identify_tradeoff.log",
    benchmark:
        f"{RESULTS}/benchmarks/identify_tradeoff.tsv"
    conda:
        ENV
    threads: SET_THREADS
    resources:
        mem_mb=800,
        runtime=6,
    params:
        tradeoff=TRADEOFF,
        search=IDENT["search"],
        tolerances=IDENT["tolerances"],
        evidence=IDENT["evidence"],
    script:
        "../scripts/identify_tradeoff.py"


rule identify_members:
    input:
        reference=REFERENCE,
        results=expand(f"{IDENT_DIR}/forms/{{form}}/result.json", form=FORMS),
        histories=expand(f"{IDENT_DIR}/forms/{{form}}/history.parquet", form=FORMS),
    output:
        models=f"{IDENT_DIR}/ensemble/members.json",
    log:
        f"{RESULTS}/logs/identify_members.log",
    benchmark:
        f"{RESULTS}/benchmarks/identify_members.tsv"
    # next after the chain to the uncertain stage: the forms and members it also needs
    priority: 5
    conda:
        ENV
    threads: SET_THREADS
    resources:
        mem_mb=700,
        runtime=8,
    params:
        selection={k: IDENT["ensemble"][k] for k in ("members", "spread", "refine")},
        tolerances=IDENT["tolerances"],
    script:
        "../scripts/identify_members.py"


rule identify_ensemble:
    input:
        reference=REFERENCE,
        models=rules.identify_members.output.models,
    output:
        members=f"{IDENT_DIR}/ensemble/members.csv",
        designs=f"{IDENT_DIR}/ensemble/designs.csv",
        cases=f"{IDENT_DIR}/ensemble/cases.csv",
        conclusions=f"{IDENT_DIR}/ensemble/conclusions.csv",
    log:
        f"{RESULTS}/logs/identify_ensemble.log",
    benchmark:
        f"{RESULTS}/benchmarks/identify_ensemble.tsv"
    conda:
        ENV
    threads: SET_THREADS
    resources:
        mem_mb=700,
        runtime=6,
    params:
        ensemble={k: IDENT["ensemble"][k] for k in ("optimisation",)},
        cases={
            c: plain(config["optimisation"]["cases"][c])
            for c in IDENT["ensemble"]["cases"]
        },
        references=config["optimisation"]["references"],
        penalty=config["optimisation"]["penalty"],
        criteria=CRITERIA,
        tolerances=IDENT["tolerances"],
    script:
        "../scripts/identify_ensemble.py"


rule identify:
    input:
        reference=REFERENCE,
        results=expand(f"{IDENT_DIR}/forms/{{form}}/result.json", form=FORMS),
        residuals=expand(f"{IDENT_DIR}/forms/{{form}}/residuals.csv", form=FORMS),
        secondary=expand(f"{IDENT_DIR}/forms/{{form}}/secondary.csv", form=FORMS),
        conclusions=rules.identify_ensemble.output.conclusions,
        tradeoff=rules.identify_tradeoff.output.table if TRADEOFF else [],
    output:
        ranking=f"{IDENT_DIR}/ranking.csv",
        groups=f"{IDENT_DIR}/groups.csv",
        parameter_set=f"{IDENT_DIR}/parameter_set.yaml",
        residuals=f"{IDENT_DIR}/residuals.csv",
        study=f"{IDENT_DIR}/study_model.csv",
        summary=f"{IDENT_DIR}/summary.json",
        trend=report(
            f"{IDENT_DIR}/table7_trend.png",
            caption="../report/figure.rst",
            category="Identification",
        ),
    log:
        f"{RESULTS}/logs/identify.log",
    benchmark:
        f"{RESULTS}/benchmarks/identify.tsv"
    conda:
        ENV
    threads: workflow.cores
    resources:
        mem_mb=700,
        runtime=5,
    params:
        forms=FORMS,
        model=MODEL,
        tolerances=IDENT["tolerances"],
        evidence=IDENT["evidence"],
        criteria=CRITERIA,
    script:
        "../scripts/identify.py"
