// `diaphragm study` as a user meets it: a study run here in one go and the same study's jobs run one by one
// by separate processes in shuffled order, some killed mid-run and rerun, give byte-identical merged files; a
// stale result (another job's id) is rerun; a failing job is a row with its failure and the merge completes;
// the Slurm scripts hold the array and its dependent merge. The base is the flat annulus (0.4 s a job).
#include <gtest/gtest.h>

#include <signal.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "tests/support/program.hpp"

namespace fs = std::filesystem;
using diaphragm::testing::files_under;
using diaphragm::testing::run_program;
using diaphragm::testing::slurp;

namespace {

// The annulus with its Mooney-Rivlin constants given (so that they can be varied), and a 3 x 2 study of
// them in which C10 = -1 is bad input for two jobs.
fs::path study_folder(const std::string& name) {
  const fs::path d = diaphragm::testing::scratch_dir("study_cli/" + name, true);
  std::string base = slurp(fs::path(DIAPHRAGM_SOURCE_DIR) / "examples" / "annulus.toml");
  const std::string lib = "library = \"HNBR70\"";
  base.replace(base.find(lib), lib.size(), "C10 = 0.7389\nC01 = 0.1847");
  std::ofstream(d / "annulus.toml") << base;
  std::ofstream(d / "study.toml") << "[study]\nname = \"annulus_material\"\nbase = \"annulus.toml\"\n"
                                     "[[study.parameter]]\nkey = \"material.C10\"\nvalues = [0.6, 0.7, -1.0]\n"
                                     "[[study.parameter]]\nkey = \"material.C01\"\nvalues = [0.15, 0.2]\n";
  return d;
}

const char* kMerged[] = {"results.csv", "summary.json", "report.md", "pictures/study_annulus_k_N_per_mm.png",
                         "pictures/study_annulus_k_N_per_mm_map.png"};

class StudyCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(DIAPHRAGM_BINARY)) GTEST_SKIP() << "diaphragm not built";
  }
};

}  // namespace

TEST_F(StudyCli, JobsRunAnywhereInAnyOrderGiveTheSameBytes) {
  const fs::path a = study_folder("local"), b = study_folder("scattered");
  auto r = run_program("study " + (a / "study.toml").string() + " --out " + (a / "out").string() + " --jobs 2 -q");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string csv = slurp(a / "out" / "results.csv");
  EXPECT_EQ(csv.rfind("job,id,status,material.C10,material.C01,annulus.k_N_per_mm", 0), 0u) << csv;
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 7);
  EXPECT_NE(csv.find(",failed,-1,0.15,"), std::string::npos) << csv;  // a row with its failure
  EXPECT_NE(csv.find("must be finite and >= 0"), std::string::npos) << csv;

  // The same study, its jobs as separate processes in shuffled order; two killed as they start, then rerun.
  r = run_program("study plan " + (b / "study.toml").string() + " --out " + (b / "out").string() + " -q");
  ASSERT_EQ(r.code, 0) << r.err;
  std::vector<int> order = {0, 1, 2, 3, 4, 5};
  std::shuffle(order.begin(), order.end(), std::mt19937(7));
  for (int i : order) {
    if (i == order[1] || i == order[3]) {
      const std::string cmd = std::string(DIAPHRAGM_BINARY) + " study run " + (b / "out").string() + " --job " +
                              std::to_string(i) + " -q & pid=$!; sleep 0.05; kill -9 $pid; wait $pid 2>/dev/null; true";
      ASSERT_EQ(std::system(cmd.c_str()), 0);
      continue;
    }
    r = run_program("study run " + (b / "out").string() + " --job " + std::to_string(i) + " -q");
    ASSERT_EQ(r.code, 0) << r.err;
  }
  r = run_program("study run " + (b / "out").string() + " --jobs 1 -q");  // what was killed
  ASSERT_EQ(r.code, 0) << r.err;
  r = run_program("study merge " + (b / "out").string() + " -q");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : kMerged) EXPECT_EQ(slurp(a / "out" / f), slurp(b / "out" / f)) << f;
  EXPECT_EQ(files_under(a / "out" / "jobs").size(), 6u);
}

TEST_F(StudyCli, AStaleResultIsRerunAndAnUnchangedOneIsNot) {
  const fs::path a = study_folder("stale");
  auto r = run_program("study " + (a / "study.toml").string() + " --out " + (a / "out").string() + " --jobs 2 -q");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto files = files_under(a / "out" / "jobs");
  ASSERT_EQ(files.size(), 6u);
  const fs::path victim = a / "out" / "jobs" / files[0];
  const std::string good = slurp(victim);
  auto j = nlohmann::ordered_json::parse(good);
  j["id"] = "0000000000000000";  // another job's result under this name
  std::ofstream(victim) << j.dump(2) << "\n";
  const auto untouched = fs::last_write_time(a / "out" / "jobs" / files[1]);
  r = run_program("study run " + (a / "out").string() + " --jobs 2 -q");
  ASSERT_EQ(r.code, 0) << r.err;
  auto k = nlohmann::json::parse(slurp(victim));
  EXPECT_EQ(k["id"], fs::path(files[0]).stem().string());
  EXPECT_EQ(fs::last_write_time(a / "out" / "jobs" / files[1]), untouched);
}

TEST_F(StudyCli, SlurmScriptsHoldTheArrayAndItsDependentMerge) {
  const fs::path a = study_folder("slurm");
  auto r = run_program("study plan " + (a / "study.toml").string() + " --out " + (a / "out").string() + " -q");
  ASSERT_EQ(r.code, 0) << r.err;
  r = run_program("study slurm " + (a / "out").string() + " --partition debug --max-running 2");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string arr = slurp(a / "out" / "slurm" / "array.sbatch"), mer = slurp(a / "out" / "slurm" / "merge.sbatch");
  EXPECT_NE(arr.find("#SBATCH --array=0-5%2"), std::string::npos) << arr;
  EXPECT_NE(arr.find("#SBATCH --partition=debug"), std::string::npos) << arr;
  EXPECT_NE(arr.find("study run " + fs::absolute(a / "out").string() + " --job \"$SLURM_ARRAY_TASK_ID\""),
            std::string::npos)
      << arr;
  EXPECT_NE(mer.find("study merge"), std::string::npos) << mer;
  EXPECT_NE(r.out.find("sbatch --dependency=afterany:$jid"), std::string::npos) << r.out;
  // Bad input: a job index outside the manifest, a folder never planned.
  r = run_program("study run " + (a / "out").string() + " --job 6");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--job"), std::string::npos) << r.err;
  r = run_program("study merge " + (a / "nothing").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("manifest.json"), std::string::npos) << r.err;
}

// The same study under mpirun with two ranks (OpenMPI from Debian; skipped without mpirun or without an MPI
// build): the jobs shared over the ranks, rank 0 merges, the same bytes as the local run.
TEST_F(StudyCli, AnMpiRunGivesTheSameBytes) {
  if (std::system("command -v mpirun >/dev/null 2>&1") != 0) GTEST_SKIP() << "mpirun not found";
  const fs::path a = study_folder("mpi_local"), b = study_folder("mpi");
  auto r = run_program("study " + (a / "study.toml").string() + " --out " + (a / "out").string() + " --jobs 2 -q");
  ASSERT_EQ(r.code, 0) << r.err;
  r = run_program("study plan " + (b / "study.toml").string() + " --out " + (b / "out").string() + " -q");
  ASSERT_EQ(r.code, 0) << r.err;
  r = run_program("study run " + (b / "out").string() + " --mpi -q", {},
                  "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun --oversubscribe -n 2 ");
  if (r.err.find("built without MPI") != std::string::npos) GTEST_SKIP() << "diaphragm built without MPI";
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : kMerged) EXPECT_EQ(slurp(a / "out" / f), slurp(b / "out" / f)) << f;
}

// The amplifier's FAR as a study quantity: the shipped amplifier with a chamber compliance, FAR at x1 = 6 mm
// with the stop at 0.8 mm, against `diaphragm amplifier`'s own map of the same case (the same response sweeps,
// the same static solve reached along other x1 stations: agreement to 1e-6).
TEST_F(StudyCli, CollectsTheAmplifiersFarWhereAsked) {
  auto split = [](const std::string& line) {
    std::vector<std::string> v;
    std::stringstream in(line);
    for (std::string c; std::getline(in, c, ',');) v.push_back(c);
    return v;
  };
  auto column = [](const std::vector<std::string>& head, const std::string& name) {
    return static_cast<std::size_t>(std::find(head.begin(), head.end(), name) - head.begin());
  };
  const fs::path d = diaphragm::testing::scratch_dir("study_cli/far", true);
  const fs::path ex = fs::path(DIAPHRAGM_SOURCE_DIR) / "examples";
  std::ofstream(d / "far.toml") << "[study]\nbase = \"" << (ex / "hfam.toml").string() << "\"\n"
                                << "far_x1_mm = [6.0]\nfar_x2_set_mm = [0.8]\n[[study.parameter]]\n"
                                   "key = \"amplifier.chamber.extra_compliance\"\nvalues = [7000.0]\n";
  auto r = run_program("study " + (d / "far.toml").string() + " --out " + (d / "out").string() + " --jobs 1 -q");
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream res(d / "out" / "results.csv");
  std::string h, row;
  std::getline(res, h);
  std::getline(res, row);
  const auto head = split(h), cells = split(row);
  const std::size_t c = column(head, "FAR_x1_6_set_0.8");
  ASSERT_LT(c, cells.size()) << h;
  const double far = std::stod(cells[c]);

  r = run_program("amplifier " + (ex / "hfam.toml").string() + " --out " + (d / "amp").string() +
                  " --no-fe-check -q --set amplifier.chamber.extra_compliance=7000");
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream map(d / "amp" / "far_map.csv");
  std::getline(map, h);
  const auto mh = split(h);
  double reference = 0;
  for (std::string line; std::getline(map, line);) {
    const auto v = split(line);
    if (std::stod(v[column(mh, "x1_mm")]) == 6 && std::stod(v[column(mh, "x2_set_mm")]) == 0.8 &&
        std::stod(v[column(mh, "initial_volume_deg")]) == 0)
      reference = std::stod(v[column(mh, "FAR")]);
  }
  ASSERT_GT(reference, 0) << h;
  EXPECT_NEAR(far, reference, 1e-6 * reference);
}
