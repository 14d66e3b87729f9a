"""Benchmark stage: protocols, trial records, the crash-safe store, the runner and reports.

Names are re-exported lazily, so ``import grasp_type_bench.bench`` (the CLI, every benchmark
worker) does not load scipy and matplotlib until a report needs them.
"""

from __future__ import annotations

from grasp_type_bench._lazy import lazy_exports

_EXPORTS: dict[str, str] = {
    "BenchmarkProtocol": "protocol",
    "SpawnRegion": "protocol",
    "available_protocols": "protocol",
    "get_protocol": "protocol",
    "register_protocol": "protocol",
    "TrialRecord": "records",
    "FAILURE_REASONS": "records",
    "RECORD_SCHEMA_VERSION": "records",
    "collect_provenance": "records",
    "ResultStore": "store",
    "ResultSet": "store",
    "read_results": "store",
    "RunSummary": "runner",
    "enumerate_tasks": "runner",
    "make_task": "runner",
    "run_benchmark": "runner",
    "wilson_interval": "metrics",
    "mcnemar_exact": "metrics",
    "build_report": "tables",
    "render": "formats",
    "write_report": "report",
    "synthetic_trial": "synthetic",
    "protocol_observations": "trial",
    "env_execution_protocol": "trial",
    "BenchmarkRunError": "errors",
    "ProtocolMismatchError": "errors",
    "RecordSchemaError": "errors",
    "ResultsNotFoundError": "errors",
    "StoreCorruptError": "errors",
    "StoreLockedError": "errors",
    "UnknownProtocolError": "errors",
}

__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
