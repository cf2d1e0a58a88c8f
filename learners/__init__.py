"""The paper's learners and what is done with them, in three packages that import one way:

- `learners.algorithms`: the learners and policies themselves (the random driver, the rule-based navigator,
  neuro-evolution, the policy gradient), their networks and the registry of kinds;
- `learners.running`: one run of a learner: the training loop, what it reports (events), stages, checkpoints'
  and converged networks' provenance, and how worker processes start;
- `learners.analysis`: what is made of runs: final metrics, statistics, studies, transfers, figures, the
  command line's output files and the reproduction of the paper.

analysis imports running and algorithms, running imports algorithms, algorithms neither
(tests/test_import_graph.py).
"""
