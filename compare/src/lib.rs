//! Metrics, figures, report and CI gate comparing an SPH and an FEM ECAP result (SPEC §5).
