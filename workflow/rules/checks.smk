# The start check of the results (included last, when every rule is known): each result at
# one of the workflow's own output paths is verified (content, the rule and output that
# wrote it, its wildcards, and the settings it was made with against this config's), and
# one that fails is deleted so that this run makes it again. Files at any other path are
# never touched. A dry run or a command that runs no job (--list-rules, --lint, ...) only
# says what it would delete.
if _CHECKS_RUN and Path(RESULTS).is_dir():
    try:
        for _msg in verify_results(
            RESULTS, output_specs(workflow.rules, RESULTS), delete=_EXECUTES
        ):
            print(f"gearwalk: {_msg}", file=sys.stderr)
    except ResultFileError as exc:
        raise WorkflowError(f"results error: {exc}")
