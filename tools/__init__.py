"""Developer tooling over this repository (not part of the installed package): docgen."""
