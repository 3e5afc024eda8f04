DOE = plain(config["doe"])
CHUNKS = range(DOE["chunks"])


rule doe_sample:
    output:
        samples=f"{RESULTS}/doe/samples.parquet",
        design=f"{RESULTS}/doe/design.json",
    params:
        n_samples=DOE["n_samples"],
        seed=DOE["seed"],
        iterations=DOE["iterations"],
        ranges=DOE["ranges"],
    resources:
        mem_mb=500,
        runtime=2,
    log:
        f"{RESULTS}/logs/doe_sample.log",
    benchmark:
        f"{RESULTS}/benchmarks/doe_sample.tsv"
    conda:
        ENV
    script:
        "../scripts/doe_sample.py"


rule doe_chunk:
    input:
        samples=rules.doe_sample.output.samples,
    output:
        chunk=f"{RESULTS}/doe/chunks/chunk_{{chunk}}.parquet",
    params:
        model=MODEL,
        criteria=CRITERIA,
        chunks=DOE["chunks"],
    wildcard_constraints:
        chunk=r"\d+",
    threads: 1
    resources:
        mem_mb=400,
        runtime=2,
    log:
        f"{RESULTS}/logs/doe_chunk_{{chunk}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/doe_chunk_{{chunk}}.tsv"
    conda:
        ENV
    script:
        "../scripts/doe_chunk.py"


rule doe:
    input:
        chunks=expand(f"{RESULTS}/doe/chunks/chunk_{{chunk}}.parquet", chunk=CHUNKS),
    output:
        responses=f"{RESULTS}/doe/responses.parquet",
    resources:
        mem_mb=300,
        runtime=1,
    log:
        f"{RESULTS}/logs/doe.log",
    benchmark:
        f"{RESULTS}/benchmarks/doe.tsv"
    conda:
        ENV
    script:
        "../scripts/doe_gather.py"


rule sensitivity:
    input:
        responses=rules.doe.output.responses,
    output:
        table=f"{RESULTS}/sensitivity/contributions.csv",
        long=f"{RESULTS}/sensitivity/contributions_long.csv",
        fits=f"{RESULTS}/sensitivity/fits.csv",
        summary=f"{RESULTS}/sensitivity/summary.json",
        figure=report(f"{RESULTS}/sensitivity/pareto_of_effects.png", caption="../report/figure.rst", category="Sensitivity"),
    params:
        ranges=DOE["ranges"],
        settings=plain(config["sensitivity"]),
    resources:
        mem_mb=500,
        runtime=2,
    log:
        f"{RESULTS}/logs/sensitivity.log",
    benchmark:
        f"{RESULTS}/benchmarks/sensitivity.tsv"
    conda:
        ENV
    script:
        "../scripts/sensitivity.py"
