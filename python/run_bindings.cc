// Run folders and recordings for Python: a recording's channels
// (monitor/recorder.h) as tables, one column per field of the topic's
// Protobuf message (found by reflection, so a field added to
// idl/flotilla.proto shows up here), a run's plan and history files, read
// and checked as `flotilla check` and `flotilla replay` read them.
#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>
#include <google/protobuf/util/json_util.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <set>
#include <variant>

#include "deploy/io/history_io.h"
#include "deploy/report/recording_history_io.h"
#include "deploy/io/run_plan.h"
#include "flotilla.pb.h"
#include "monitor/mcap_reader.h"
#include "monitor/recorder.h"
#include "monitor/recording_history.h"
#include "python/bindings.h"
#include "python/columns.h"

namespace flotilla::python {
namespace {

namespace py = pybind11;
namespace gp = google::protobuf;

std::string JsonOf(const gp::Message& m) {
  std::string out;
  gp::util::JsonPrintOptions o;
  o.preserve_proto_field_names = true;
  o.always_print_primitive_fields = true;
  if (!gp::util::MessageToJsonString(m, &out, o).ok()) throw Error("cannot print a " + m.GetTypeName() + " as JSON");
  return out;
}

// One column of a table: a scalar field's values, row by row.
struct Column {
  std::string name;
  const gp::FieldDescriptor* field = nullptr;  // null: the time column
  std::variant<std::vector<uint32_t>, std::vector<int32_t>, std::vector<uint64_t>, std::vector<int64_t>,
               std::vector<double>, std::vector<uint8_t>>
      values;
  bool is_bool = false;
};

// A topic's messages as rows: "time" (simulated seconds, the message's
// sim_time_ns or its log time), then every singular scalar field.
class Table {
 public:
  explicit Table(const gp::Descriptor& d) {
    columns_.push_back({"time", nullptr, std::vector<double>{}, false});
    for (int i = 0; i < d.field_count(); ++i) {
      const gp::FieldDescriptor* f = d.field(i);
      if (f->is_repeated()) continue;
      Column c{f->name(), f, std::vector<double>{}, false};
      switch (f->cpp_type()) {
        case gp::FieldDescriptor::CPPTYPE_UINT32: c.values = std::vector<uint32_t>{}; break;
        case gp::FieldDescriptor::CPPTYPE_INT32: c.values = std::vector<int32_t>{}; break;
        case gp::FieldDescriptor::CPPTYPE_ENUM: c.values = std::vector<int32_t>{}; break;
        case gp::FieldDescriptor::CPPTYPE_UINT64: c.values = std::vector<uint64_t>{}; break;
        case gp::FieldDescriptor::CPPTYPE_INT64: c.values = std::vector<int64_t>{}; break;
        case gp::FieldDescriptor::CPPTYPE_DOUBLE:
        case gp::FieldDescriptor::CPPTYPE_FLOAT: break;
        case gp::FieldDescriptor::CPPTYPE_BOOL:
          c.values = std::vector<uint8_t>{};
          c.is_bool = true;
          break;
        default: continue;  // strings and messages: not a column
      }
      columns_.push_back(std::move(c));
    }
  }

  void Add(const gp::Message& m, uint64_t log_time_ns) {
    const gp::Reflection& r = *m.GetReflection();
    const gp::FieldDescriptor* sim = m.GetDescriptor()->FindFieldByName("sim_time_ns");
    const int64_t t = sim ? r.GetInt64(m, sim) : static_cast<int64_t>(log_time_ns);
    std::get<std::vector<double>>(columns_[0].values).push_back(static_cast<double>(t) * 1e-9);
    for (size_t i = 1; i < columns_.size(); ++i) {
      Column& c = columns_[i];
      const gp::FieldDescriptor* f = c.field;
      std::visit(
          [&](auto& v) {
            using V = typename std::decay_t<decltype(v)>::value_type;
            switch (f->cpp_type()) {
              case gp::FieldDescriptor::CPPTYPE_UINT32: v.push_back(static_cast<V>(r.GetUInt32(m, f))); break;
              case gp::FieldDescriptor::CPPTYPE_INT32: v.push_back(static_cast<V>(r.GetInt32(m, f))); break;
              case gp::FieldDescriptor::CPPTYPE_ENUM: v.push_back(static_cast<V>(r.GetEnumValue(m, f))); break;
              case gp::FieldDescriptor::CPPTYPE_UINT64: v.push_back(static_cast<V>(r.GetUInt64(m, f))); break;
              case gp::FieldDescriptor::CPPTYPE_INT64: v.push_back(static_cast<V>(r.GetInt64(m, f))); break;
              case gp::FieldDescriptor::CPPTYPE_DOUBLE: v.push_back(static_cast<V>(r.GetDouble(m, f))); break;
              case gp::FieldDescriptor::CPPTYPE_FLOAT: v.push_back(static_cast<V>(r.GetFloat(m, f))); break;
              case gp::FieldDescriptor::CPPTYPE_BOOL: v.push_back(static_cast<V>(r.GetBool(m, f) ? 1 : 0)); break;
              default: break;
            }
          },
          c.values);
    }
  }

  py::dict ToPython() const {
    py::dict d;
    for (const Column& c : columns_) {
      if (c.is_bool) {
        d[py::str(c.name)] = Bools(std::get<std::vector<uint8_t>>(c.values));
      } else {
        std::visit([&](const auto& v) { d[py::str(c.name)] = Array(v); }, c.values);
      }
    }
    return d;
  }

 private:
  std::vector<Column> columns_;
};

// Pose blocks flattened: one row a robot's pose.
struct Poses {
  std::vector<double> t, x, y, yaw;
  std::vector<uint32_t> robot;
  void Add(const pb::PoseBlock& b) {
    const int n = std::min({b.x_m_size(), b.y_m_size(), b.yaw_rad_size()});
    for (int i = 0; i < n; ++i) {
      t.push_back(static_cast<double>(b.sim_time_ns()) * 1e-9);
      robot.push_back(b.first_robot() + static_cast<uint32_t>(i));
      x.push_back(b.x_m(i));
      y.push_back(b.y_m(i));
      yaw.push_back(b.yaw_rad(i));
    }
  }
  py::dict ToPython() const {
    py::dict d;
    d["time"] = Array(t);
    d["robot"] = Array(robot);
    d["x"] = Array(x);
    d["y"] = Array(y);
    d["yaw"] = Array(yaw);
    return d;
  }
};

// The tables a recording can hold, by channel.
std::unique_ptr<gp::Message> MessageFor(const std::string& topic) {
  namespace t = monitor::topics;
  if (topic == t::kRobotStatus) return std::make_unique<pb::RobotStatus>();
  if (topic == t::kRuleEvent) return std::make_unique<pb::RuleEvent>();
  if (topic == t::kLatchState) return std::make_unique<pb::LatchState>();
  if (topic == t::kWorldStatus) return std::make_unique<pb::WorldStatus>();
  if (topic == t::kClock) return std::make_unique<pb::Clock>();
  if (topic == t::kLink) return std::make_unique<pb::LinkMessage>();
  return nullptr;
}

class Recording {
 public:
  explicit Recording(const std::string& path) : path_(path) {
    auto r = monitor::McapReader::Open(path);
    if (!r.ok()) throw Error(r.status().message());
    reader_ = std::move(r).value();
  }

  py::dict Integrity() const {
    const monitor::McapIntegrity& i = reader_->integrity();
    py::dict d;
    d["complete"] = i.complete;
    d["indexed"] = i.indexed;
    d["file_bytes"] = i.file_bytes;
    d["bytes_lost"] = i.bytes_lost;
    d["chunks_dropped"] = i.chunks_dropped;
    d["what"] = i.what;
    return d;
  }

  std::map<std::string, uint64_t> Counts() const {
    std::map<std::string, uint64_t> out;
    for (const auto& [id, ch] : reader_->channels()) {
      auto it = reader_->statistics().channel_message_counts.find(id);
      out[ch.topic] += it == reader_->statistics().channel_message_counts.end() ? 0 : it->second;
    }
    return out;
  }

  std::string PlanJson() const {
    auto plan = monitor::PlanOfRecording(*reader_);
    if (!plan.ok()) throw Error(path_ + ": " + plan.status().message());
    return JsonOf(*plan);
  }

  // A channel's messages in log-time order as columns; a channel the
  // recording lacks gives an empty table. Samples that do not parse are
  // counted, not kept ("skipped").
  py::dict Channel(const std::string& topic) const {
    const bool poses = topic == monitor::topics::kPose;
    std::unique_ptr<gp::Message> proto = poses ? std::make_unique<pb::PoseBlock>() : MessageFor(topic);
    if (!proto) throw Error("a recording has no table for " + topic);
    Table table(*proto->GetDescriptor());
    Poses pose_rows;
    uint64_t skipped = 0;
    Status st;
    {
      py::gil_scoped_release nogil;
      if (auto ch = reader_->ChannelByTopic(topic)) {
        const std::set<uint16_t> only = {*ch};
        st = reader_->Read(
            0, UINT64_MAX,
            [&](const monitor::mcap::Message& m) {
              proto->Clear();
              if (!proto->ParseFromArray(m.data.data(), static_cast<int>(m.data.size()))) {
                ++skipped;
              } else if (poses) {
                pose_rows.Add(static_cast<const pb::PoseBlock&>(*proto));
              } else {
                table.Add(*proto, m.log_time);
              }
              return true;
            },
            &only);
      }
    }
    Check(st.WithPrefix(path_));
    py::dict out;
    out["columns"] = poses ? pose_rows.ToPython() : table.ToPython();
    out["skipped"] = skipped;
    return out;
  }

  // The run's history rebuilt from its rule events, as `flotilla check`
  // rebuilds it (a run whose world died still has one).
  py::dict History() const {
    deploy::LoadedHistory h = Take(deploy::LoadRecordingHistory(*reader_, path_));
    return HistoryColumns(h.runs.front().history);
  }

 private:
  std::string path_;
  std::unique_ptr<monitor::McapReader> reader_;
};

// A history file (history.pb, `flotilla sim --history`), or a recording:
// every run's history, as `flotilla check` reads it.
py::list LoadHistory(const std::string& path) {
  deploy::LoadedHistory h;
  if (deploy::IsRecording(path)) {
    h = Take(deploy::LoadRecordingHistory(*Take(monitor::McapReader::Open(path)), path));
  } else {
    h = Take(deploy::LoadHistoryFile(path));
  }
  py::list runs;
  for (const deploy::HistoryRun& r : h.runs) {
    py::dict d = HistoryColumns(r.history);
    d["run"] = r.run;
    runs.append(d);
  }
  return runs;
}

}  // namespace

void BindRuns(py::module_& m) {
  py::class_<Recording>(m, "_Recording")
      .def(py::init<const std::string&>())
      .def("integrity", &Recording::Integrity)
      .def("counts", &Recording::Counts)
      .def("plan_json", &Recording::PlanJson)
      .def("channel", &Recording::Channel)
      .def("history", &Recording::History);
  m.def("_load_history", &LoadHistory);
  m.def("_load_plan_json", [](const std::string& path) { return JsonOf(Take(deploy::LoadRunPlan(path)).proto); });
}

}  // namespace flotilla::python
