"""Design types: one module each, declaring NAME, HELP, optionally add_arguments(parser) for
options of its own, and coded(n_factors, options) -> array of coded runs (or generate(factors,
options) -> Generated). rsm.designs discovers them; ``options`` holds make_design's options."""
