# Default command-line options of the workflow (pass with --workflow-profile
# workflow/profiles/default when running from the repository root).
cores: 2
rerun-incomplete: true
printshellcmds: true
show-failed-logs: true
keep-going: false
latency-wait: 5
