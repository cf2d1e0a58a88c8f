"""What is made of runs: final metrics, statistics, studies and transfers, figures and the palette, the command
line's output files, and the reproduction of the paper (reproduction/)."""
