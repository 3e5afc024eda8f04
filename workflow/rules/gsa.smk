# Global-sensitivity cross-check (issue 11): SALib's delta and RBD-FAST on the DOE samples,
# Sobol' indices from a Saltelli design of its own (simulated in chunks).
GSA = plain(config["gsa"])
GSA_CHUNKS = range(GSA["chunks"])


rule gsa_sample:
    output:
        samples=f"{RESULTS}/gsa/samples.parquet",
    log:
        f"{RESULTS}/logs/gsa_sample.log",
    benchmark:
        f"{RESULTS}/benchmarks/gsa_sample.tsv"
    conda:
        ENV
    resources:
        mem_mb=700,
        runtime=5,
    params:
        ranges=DOE["ranges"],
        n_base=GSA["n_base"],
        seed=GSA["seed"],
    script:
        "../scripts/gsa_sample.py"


use rule doe_chunk as gsa_chunk with:
    input:
        samples=rules.gsa_sample.output.samples,
    output:
        chunk=f"{RESULTS}/gsa/chunks/chunk_{{chunk}}.parquet",
    log:
        f"{RESULTS}/logs/gsa_chunk_{{chunk}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/gsa_chunk_{{chunk}}.tsv"
    # a Saltelli chunk runs longer than a DOE chunk (the study's: 2816 runs against 250)
    resources:
        mem_mb=700,
        runtime=7,
    params:
        model=MODEL,
        criteria=CRITERIA,
        chunks=GSA["chunks"],


use rule doe as gsa_gather with:
    input:
        samples=rules.gsa_sample.output.samples,
        chunks=expand(f"{RESULTS}/gsa/chunks/chunk_{{chunk}}.parquet", chunk=GSA_CHUNKS),
    output:
        responses=f"{RESULTS}/gsa/responses.parquet",
    log:
        f"{RESULTS}/logs/gsa_gather.log",
    benchmark:
        f"{RESULTS}/benchmarks/gsa_gather.tsv"


rule gsa:
    input:
        doe=rules.doe.output.responses,
        sobol=f"{RESULTS}/gsa/responses.parquet",
        contributions=rules.sensitivity.output.table,
        fits=rules.sensitivity.output.fits,
    output:
        indices=f"{RESULTS}/gsa/indices.csv",
        agreement=f"{RESULTS}/gsa/agreement.csv",
        summary=f"{RESULTS}/gsa/summary.json",
        figure=report(
            f"{RESULTS}/gsa/gsa.png",
            caption="../report/figure.rst",
            category="Sensitivity",
        ),
    log:
        f"{RESULTS}/logs/gsa.log",
    benchmark:
        f"{RESULTS}/benchmarks/gsa.tsv"
    conda:
        ENV
    resources:
        mem_mb=800,
        runtime=5,
    params:
        resamples=GSA["resamples"],
        sobol_resamples=GSA["sobol_resamples"],
        seed=GSA["seed"],
        r2_trust=GSA["r2_trust"],
    script:
        "../scripts/gsa.py"
