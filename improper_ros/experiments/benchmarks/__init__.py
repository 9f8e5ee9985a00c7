"""BENCHMARKS.md: the registry of benches (registry), the document made whole from their JSON (document),
and the renderers of the sections whose benches have no experiment folder of their own (sections)."""
