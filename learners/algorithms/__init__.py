"""The paper's learners and policies: the random driver, the rule-based navigator, neuro-evolution, the policy
gradient (OLPOMDP), their networks and network files, and the registry of kinds."""
