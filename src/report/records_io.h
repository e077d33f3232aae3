#pragma once
// records.jsonl (one eval::Record per line, the lossless form) and records.csv
// (flat, one row per record, for pandas). Units: metres, degrees, centimetres as
// the field names say; rotations are row-major 3x3.
//
// records.jsonl line:
//   {"suite": "smoke", "frame": 3, "instance": 2, "category": "mug", "score": 0.9,
//    "handle_visible": true, "factors": {"noise": "0.5"},
//    "gt":   {"R": [9 numbers, row-major], "t": [x, y, z], "s": [sx, sy, sz]},
//    "pred": {"R": [...], "t": [...], "s": [...]} | null,
//    "failure": "too few points (12 < 32)" | null,
//    "errors": {"rotation_deg": .., "translation_cm": .., "size_rel": [3],
//               "iou_legacy": .., "iou_true": ..} | null,
//    "latency_ms": estimator wall time for the object | null (not measured; optional)}
// latency_ms (records.csv: the last column) is the one field that differs
// between two runs of the same suite and seed; every other byte is reproducible.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/fs.h"
#include "eval/record.h"

namespace rbpsim::report {

nlohmann::json RecordToJson(const eval::Record& record);
/// Parses one record; throws InputError prefixed with `where` (e.g. "file:12").
/// Errors are recomputed from gt and pred, so a file cannot carry stale errors.
eval::Record RecordFromJson(const nlohmann::json& j, const std::string& where);

/// Writes records.jsonl atomically (core/fs.h WriteFileAtomic).
void WriteRecordsJsonl(const fs::path& path, const std::vector<eval::Record>& records);
/// Reads records.jsonl; throws InputError "path:line: what" on malformed input.
std::vector<eval::Record> ReadRecordsJsonl(const fs::path& path);

/// Flat CSV, header + one row per record; factor columns are "factor.<name>" over
/// the union of factor names. Written atomically.
std::string RecordsCsv(const std::vector<eval::Record>& records);
void WriteRecordsCsv(const fs::path& path, const std::vector<eval::Record>& records);

}  // namespace rbpsim::report
