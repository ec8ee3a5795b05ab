"""Report results: the one results-folder writer, figures, the HTML page, and a writer per
command (simulate, reach, analytic)."""
