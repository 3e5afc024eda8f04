# Design of experiments (Section 4): optimal LHS, per-sample simulation chunks, gather.
DOE = plain(config["doe"])
CHUNKS = range(DOE["chunks"])


rule doe_sample:
    output:
        samples=f"{RESULTS}/doe/samples.parquet",
        design=f"{RESULTS}/doe/design.json",
    log:
        f"{RESULTS}/logs/doe_sample.log",
    benchmark:
        f"{RESULTS}/benchmarks/doe_sample.tsv"
    conda:
        ENV
    resources:
        mem_mb=800,
        runtime=6,
    params:
        n_samples=DOE["n_samples"],
        seed=DOE["seed"],
        iterations=DOE["iterations"],
        ranges=DOE["ranges"],
    script:
        "../scripts/doe_sample.py"


rule doe_chunk:
    input:
        samples=rules.doe_sample.output.samples,
    output:
        chunk=f"{RESULTS}/doe/chunks/chunk_{{chunk}}.parquet",
    log:
        f"{RESULTS}/logs/doe_chunk_{{chunk}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/doe_chunk_{{chunk}}.tsv"
    wildcard_constraints:
        chunk=r"\d+",
    conda:
        ENV
    threads: 1
    resources:
        mem_mb=700,
        runtime=5,
    params:
        model=MODEL,
        criteria=CRITERIA,
        chunks=DOE["chunks"],
    script:
        "../scripts/doe_chunk.py"


rule doe:
    input:
        samples=rules.doe_sample.output.samples,
        chunks=expand(f"{RESULTS}/doe/chunks/chunk_{{chunk}}.parquet", chunk=CHUNKS),
    output:
        responses=f"{RESULTS}/doe/responses.parquet",
    log:
        f"{RESULTS}/logs/doe.log",
    benchmark:
        f"{RESULTS}/benchmarks/doe.tsv"
    conda:
        ENV
    resources:
        mem_mb=600,
        runtime=5,
    script:
        "../scripts/doe_gather.py"
