#pragma once
// `rbpsim bench`: the project's performance figures in one table.
//
// Each module contributes one section, in its own bench_<module>.cc, and
// registers it as the commands are: an Add<Module>Bench function declared
// here, compiled in by src/app/CMakeLists.txt when the module is part of the
// build and called by cmd_bench.cc under the module's RBPSIM_HAVE_ definition.

#include <functional>
#include <string>
#include <vector>

namespace rbpsim::app {

struct BenchContext {
  int threads = 2;   ///< the --threads of the run (sections may add a 1-thread row)
  int repeats = 30;  ///< timed repetitions per figure (medians are reported)
};

/// Rows of (section, figure, threads, value, unit, note), printed as one table.
class BenchTable {
 public:
  void Add(const std::string& section, const std::string& figure, int threads, double value,
           const std::string& unit, const std::string& note = "");
  void Print() const;

 private:
  struct Row {
    std::string section, figure;
    int threads;
    double value;
    std::string unit, note;
  };
  std::vector<Row> rows_;
};

struct BenchSection {
  std::string name;  ///< what --only names
  std::string what;  ///< one line for --list
  std::function<void(const BenchContext&, BenchTable*)> run;
};
using BenchSections = std::vector<BenchSection>;

void AddRendererBench(BenchSections* sections);   // bench_renderer.cc (RBPSIM_HAVE_RENDERER)
void AddShapesBench(BenchSections* sections);     // bench_shapes.cc (RBPSIM_HAVE_SHAPES)
void AddSynthesisBench(BenchSections* sections);  // bench_synthesis.cc (RBPSIM_HAVE_SCENE)
void AddTrainBench(BenchSections* sections);      // bench_train.cc (RBPSIM_HAVE_TRAIN)
void AddPoseBench(BenchSections* sections);       // bench_pose.cc (RBPSIM_HAVE_POSE)

}  // namespace rbpsim::app
