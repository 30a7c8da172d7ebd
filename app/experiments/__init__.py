"""The papers' experiments: declared (spec), run and cached (runner), reported (report)."""

BACKENDS = ("local", "ray")  # where an experiment's trials run
# The experiments that had their own command before the runner, by their old names.
ALIASES = {"table6": "seed000-table6", "grip": "seed001-fig10"}
