"""Design types: one module each, found by rsm.designs (rsm.registry.discover). A type declares

    NAME = "plackett-burman"        # the --type name (unique)
    HELP = "one line for rsm design --help"

    def add_arguments(group):       # optional: options of its own, e.g.
        group.add_argument("--foldover", action="store_true", help="...")

    def coded(n_factors, options):  # -> array (runs, n_factors) of coded runs
        ...                         # or generate(factors, options) -> rsm.designs.generated.Generated

    MODEL = "quadratic"             # optional: the model the design is for; rsm design warns when
                                    # its runs cannot estimate it
    def default_center(n_factors, options):   # optional: centre runs when --center is not given
        ...                                   # (else 0)

``options`` holds make_design's options as attributes: the shared ``criterion``, ``seed``,
``center`` and ``replicates`` and every type's own, each under its argparse ``dest`` with its
argparse default (``options.foldover``), so an option declared in add_arguments is also a keyword
of ``make_design`` -- nothing else to edit. An option's name must not be another type's (an
option two types share is declared once in rsm/cli/commands/design.py, as --criterion is); the
command refuses a type's option given with another --type. A module lacking NAME, HELP or
coded/generate, or repeating a NAME, is refused in one line naming its file. pydoe is called
only in rsm/designs/pydoe_backend.py, which checks the run count first: a type needing a pydoe
function not wrapped there yet adds it there (the one second file)."""
