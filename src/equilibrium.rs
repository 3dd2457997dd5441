//! The Nash equilibrium x* as the solution of VI(𝒳, F) (Remark 1). Filled in by issue #3.
