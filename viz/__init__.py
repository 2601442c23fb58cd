"""taptraj's Rerun layer (installed as ``taptraj.viz``). See viz/README.md for the schema."""
