"""The papers' experiments: declared (spec), run (runner) and cached (cache), reported (report)."""

BACKENDS = ("local", "ray")  # where an experiment's trials run
# The experiments that had their own command before the runner, by their old names.
ALIASES = {
    "table2": "seed000-table2",
    "table3": "seed000-table3",
    "table4": "seed000-table4",
    "table6": "seed000-table6",
    "grip": "seed001-fig10",
}
