# Entry point at the top of the repository; the workflow is in workflow/Snakefile.
include: "workflow/Snakefile"


# An included file cannot set the default target, so name it here.
rule default:
    default_target: True
    input:
        rules.all.input,
    localrule: True
