# Downsampled run for CI (use with --configfile config/ci.yaml): the same sweeps with fewer
# seeds, steps and densities, in config/ci_sweeps/. Takes well under 3 minutes on 2 cores.
sweeps_dir: config/ci_sweeps
bootstrap_resamples: 200
