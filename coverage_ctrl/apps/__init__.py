"""What a user runs: the command line, sweeps, figures and the HTML report."""
