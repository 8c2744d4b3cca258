//! The perf-settle throughput case (`/work/shared/notes/perf-settle/CASE.md`).
