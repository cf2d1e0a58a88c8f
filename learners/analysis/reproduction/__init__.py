"""The paper reproduced: its figures and table as studies (items), the measures and rules that judge its findings,
and the report (docs/results.md is its output at the paper's scale)."""
