"""Backend services: ingestion, health and alarms, baselines, reads; no HTTP in here."""
