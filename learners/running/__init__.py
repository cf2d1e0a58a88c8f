"""One run of a learner: the training loop, what it reports (events) and how it travels, stages, provenance of
its networks, the test gate, and how worker processes start."""
