// Runs the glint executable as a user would and checks exit codes, messages and output files.
#include "test_util.h"

#include "accel/embree_scene.h"
#include "film/image_io.h"

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

using glint::test::temp_path;

namespace {

struct GlintRun {
    int status = -1;
    std::string err;
    std::string out;
};

/// Runs glint with `args`, after `env_prefix` (such as "env -u DISPLAY").
GlintRun run_glint(const std::string& args, const std::string& env_prefix = "") {
    // ctest runs tests in parallel processes: each run gets its own capture files.
    static int counter = 0;
    std::string tag = std::to_string(::getpid()) + "_" + std::to_string(counter++);
    std::string err_file = temp_path("cli_stderr_" + tag + ".txt"), out_file = temp_path("cli_stdout_" + tag + ".txt");
    std::string cmd = env_prefix + " " + std::string(GLINT_EXECUTABLE) + " " + args + " >" + out_file + " 2>" + err_file + " </dev/null";
    int raw = std::system(cmd.c_str());
    GlintRun r;
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    std::stringstream e, o;
    e << std::ifstream(err_file).rdbuf();
    o << std::ifstream(out_file).rdbuf();
    r.err = e.str();
    r.out = o.str();
    std::remove(err_file.c_str());
    std::remove(out_file.c_str());
    return r;
}

bool exists(const std::string& p) { return std::ifstream(p).good(); }

int line_count(const std::string& s) {
    int n = 0;
    for (char c : s) n += c == '\n';
    return n;
}

void write_file(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

std::string read_file(const std::string& path) {
    std::ifstream f(path);
    return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

/// Expects a usage error: exit status 2, one line on stderr containing `needle`, and no output file.
void expect_usage_error(const std::string& args, const std::string& needle, const std::string& out) {
    std::remove(out.c_str());
    GlintRun r = run_glint(args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
    EXPECT_EQ(line_count(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << "stderr: " << r.err;
    EXPECT_FALSE(exists(out)) << out;
}

}  // namespace

TEST(Cli, ScenesListsEveryBuiltinScene) {
    GlintRun r = run_glint("scenes");
    EXPECT_EQ(r.status, 0);
    EXPECT_EQ(line_count(r.out), 12);
    for (const char* name : {"cover", "three-spheres", "bouncing-spheres", "checkered-spheres", "earth", "perlin-spheres",
                             "quads", "simple-light", "cornell-box", "cornell-smoke", "final", "cornell-glass"})
        EXPECT_NE(r.out.find(std::string(name) + " "), std::string::npos) << name;
}

TEST(Cli, RenderWritesPngAndPfmWithHeightFromAspect) {
    std::string png = temp_path("cli.png"), pfm = temp_path("cli.pfm");
    std::remove(png.c_str());
    GlintRun r = run_glint("render --scene three-spheres --out " + png + " --width 32 --spp 2");
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.err.find("32x18"), std::string::npos) << r.err;  // 32 / (16/9) = 18
    EXPECT_NE(r.err.find("samples/s"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("dropped (non-finite) 0, negative 0, self-hits 0"), std::string::npos) << r.err;
    std::ifstream f(png, std::ios::binary);
    char sig[4] = {};
    f.read(sig, 4);
    EXPECT_EQ(std::string(sig + 1, 3), "PNG");
    r = run_glint("render --scene quads --out " + pfm + " --width 16 --height 8 --spp 1 --threads 1 --seed 9");
    ASSERT_EQ(r.status, 0) << r.err;
    glint::Result<glint::FloatImage> img = glint::load_pfm(pfm);
    ASSERT_TRUE(img.ok()) << img.error();
    EXPECT_EQ(img->width, 16);
    EXPECT_EQ(img->height, 8);
}

TEST(Cli, ThreadCountDoesNotChangeTheImage) {
    std::string a = temp_path("t1.png"), b = temp_path("t2.png");
    ASSERT_EQ(run_glint("render --scene final --out " + a + " --width 40 --spp 3 --threads 1").status, 0);
    ASSERT_EQ(run_glint("render --scene final --out " + b + " --width 40 --spp 3 --threads 2").status, 0);
    std::stringstream sa, sb;
    sa << std::ifstream(a, std::ios::binary).rdbuf();
    sb << std::ifstream(b, std::ios::binary).rdbuf();
    EXPECT_EQ(sa.str(), sb.str());
    EXPECT_GT(sa.str().size(), 100u);
}

TEST(Cli, ExportThenRenderGivesTheSameImage) {
    // PFM: the pixels alone (a PNG also says which scene argument made it).
    std::string json = temp_path("exported.json"), a = temp_path("builtin.pfm"), b = temp_path("fromjson.pfm");
    ASSERT_EQ(run_glint("export --scene cornell-smoke --out " + json).status, 0);
    ASSERT_EQ(run_glint("render --scene cornell-smoke --out " + a + " --width 24 --spp 2").status, 0);
    ASSERT_EQ(run_glint("render --scene " + json + " --out " + b + " --width 24 --spp 2").status, 0);
    std::stringstream sa, sb;
    sa << std::ifstream(a, std::ios::binary).rdbuf();
    sb << std::ifstream(b, std::ios::binary).rdbuf();
    EXPECT_EQ(sa.str(), sb.str());
}

TEST(Cli, BadInputIsOneLineExitTwoAndNoFile) {
    std::string out = temp_path("bad.png");
    expect_usage_error("render --scene nosuch --out " + out, "unknown scene 'nosuch'", out);
    expect_usage_error("render --scene nosuch --out " + out, "cornell-box", out);  // lists the known ones
    expect_usage_error("render --scene cover --out " + out + " --spp abc", "--spp", out);
    expect_usage_error("render --scene cover --out " + out + " --width 12x", "--width", out);
    expect_usage_error("render --scene cover --out " + out + " --width 0", "--width must be a positive integer", out);
    expect_usage_error("render --scene cover --out " + out + " --height -4", "--height must be a positive integer", out);
    expect_usage_error("render --scene cover --out " + out + " --spp 0", "--spp must be a positive integer", out);
    expect_usage_error("render --scene cover --out " + out + " --depth -1", "--depth", out);
    expect_usage_error("render --scene cover --out " + out + " --seed -1", "--seed", out);
    expect_usage_error("render --scene cover --out " + out + " --threads 0", "--threads must be a positive integer", out);
    expect_usage_error("render --scene cover --out " + out + " --width 100000 --height 100000", "too large", out);
    expect_usage_error("render --scene cover --out " + out + " --frobnicate 3", "frobnicate", out);
    expect_usage_error("render --scene cover", "--out", out);
    expect_usage_error("render --scene cover --out /nonexistent/dir/x.png --spp 1", "/nonexistent/dir/x.png", out);
    expect_usage_error("render --scene cover --out " + temp_path("bad.jpg"), "unknown image extension", temp_path("bad.jpg"));
    expect_usage_error("nosuchcommand", "nosuchcommand", out);

    std::string broken = temp_path("broken.json");
    write_file(broken, "{\n \"camera\": {\n  \"vfov\": 20,\n  ]\n}\n");
    expect_usage_error("render --scene " + broken + " --out " + out, "broken.json:4:", out);
    std::string unknown_mat = temp_path("unknown_material.json");
    write_file(unknown_mat, R"({"camera": {"look_from": [0,0,5], "look_at": [0,0,0], "vfov": 40},
      "materials": [{"type": "velvet", "albedo": [1,1,1]}]})");
    expect_usage_error("render --scene " + unknown_mat + " --out " + out, "unknown material type 'velvet'", out);
    std::string missing = temp_path("missing_field.json");
    write_file(missing, R"({"camera": {"look_from": [0,0,5], "look_at": [0,0,0], "vfov": 40},
      "materials": [{"type": "lambertian", "albedo": [1,1,1]}],
      "objects": [{"type": "quad", "q": [0,0,0], "u": [1,0,0], "material": 0}]})");
    expect_usage_error("render --scene " + missing + " --out " + out, "missing field 'v'", out);
    std::string negative = temp_path("negative.json");
    write_file(negative, R"({"camera": {"look_from": [0,0,5], "look_at": [0,0,0], "vfov": 40},
      "materials": [{"type": "lambertian", "albedo": [1,1,1]}],
      "objects": [{"type": "sphere", "center": [0,0,0], "radius": -2, "material": 0}]})");
    expect_usage_error("render --scene " + negative + " --out " + out, "radius must be positive", out);
    expect_usage_error("export --scene cover --out " + temp_path("x.txt"), "must end in .json", temp_path("x.txt"));
}

TEST(Cli, FailedRenderKeepsAnExistingFile) {
    std::string out = temp_path("keep.png");
    write_file(out, "precious");
    GlintRun r = run_glint("render --scene cover --out " + out + " --spp 0");
    EXPECT_EQ(r.status, 2);
    std::stringstream s;
    s << std::ifstream(out).rdbuf();
    EXPECT_EQ(s.str(), "precious");
    std::remove(out.c_str());
}

TEST(Cli, ViewerWithoutADisplaySaysSoAndExitsTwo) {
    GlintRun r = run_glint("--scene cover", "env -u DISPLAY -u WAYLAND_DISPLAY");
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_NE(r.err.find("no display"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("xvfb-run"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("glint render"), std::string::npos) << r.err;
}

TEST(Cli, ViewerOptionsAreValidated) {
    std::string out = temp_path("never.png");
    expect_usage_error("--size 12by7", "--size", out);
    expect_usage_error("--size 0x100", "--size", out);
    expect_usage_error("--screenshot " + out, "--exit-after-spp", out);
    expect_usage_error("--exit-after-spp -3", "--exit-after-spp", out);
}

TEST(Cli, RendersTheExampleSceneFileOfTheDocs) {
    std::string out = temp_path("example.png");
    GlintRun r = run_glint("render --scene " + std::string(GLINT_SOURCE_DIR) + "/assets/scenes/example.json --out " + out +
                           " --width 48 --spp 2");
    EXPECT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.err.find("48x27"), std::string::npos) << r.err;
    EXPECT_TRUE(exists(out));
}

TEST(Cli, StressPrintsATableWritesJsonAndChecksItsInput) {
    std::string json = temp_path("stress.json");
    std::remove(json.c_str());
    GlintRun r = run_glint("stress --scene cornell-box --width 24 --spp 4 --scales 1e-3,1 --offsets 0,1e6 --json " + json);
    ASSERT_EQ(r.status, 0) << r.out << r.err;
    EXPECT_NE(r.out.find("reference"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("every variant matches the unit scene"), std::string::npos) << r.out;
    EXPECT_EQ(line_count(r.out), 1 + 1 + 4 + 1) << r.out;  // header, reference, 2 x 2 variants, summary
    std::string text = read_file(json);
    EXPECT_NE(text.find("\"scale\": 0.001"), std::string::npos) << text;
    EXPECT_NE(text.find("\"self_hits\": 0"), std::string::npos) << text;

    std::string out = temp_path("stress-bad.json");
    expect_usage_error("stress --scene cornell-box --scales 0,1 --json " + out, "--scales", out);
    expect_usage_error("stress --scene cornell-box --scales nan --json " + out, "--scales", out);
    expect_usage_error("stress --scene cornell-box --offsets inf --json " + out, "--offsets", out);
    expect_usage_error("stress --scene cornell-box --spp 1 --json " + out, "--spp must be at least 2", out);
    expect_usage_error("stress --scene cornell-box --width -3 --json " + out, "--width", out);
    expect_usage_error("stress --scene nosuch --json " + out, "unknown scene 'nosuch'", out);
    expect_usage_error("stress --scene cornell-box --json /nonexistent/dir/s.json", "/nonexistent/dir/s.json", out);
}

TEST(Cli, BenchTimesAWorkloadWritesJsonRowsAndChecksItsInput) {
    std::string json = temp_path("bench.json");
    std::remove(json.c_str());
    GlintRun r = run_glint("bench --scenes cover --threads 1 --repeat 2 --json " + json);
    ASSERT_EQ(r.status, 0) << r.out << r.err;
    EXPECT_NE(r.out.find("Mrays/cpu-s"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("2 runs each, best and median"), std::string::npos) << r.out;
    std::string text = read_file(json);
    for (const char* key : {"\"scene\": \"cover\"", "\"width\": 400", "\"height\": 225", "\"spp\": 16", "\"depth\": 50",
                            "\"threads\": 1", "\"accel\": \"bvh\"", "\"integrator\": \"books\"", "\"build_s\"", "\"wall_s\"",
                            "\"cpu_s\"", "\"samples\": 1440000", "\"rays\"", "\"mrays_per_cpu_s\"", "\"run\": 1", "\"run\": 2"})
        EXPECT_NE(text.find(key), std::string::npos) << key << " in " << text;
    // One row a run.
    size_t rows = 0;
    for (size_t at = text.find("\"scene\""); at != std::string::npos; at = text.find("\"scene\"", at + 1)) ++rows;
    EXPECT_EQ(rows, 2u) << text;
    r = run_glint("bench --build 1000");
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.out.find("bytes per primitive"), std::string::npos) << r.out;

    std::string out = temp_path("bench-bad.json");
    expect_usage_error("bench --scenes nosuch --json " + out, "no workload 'nosuch'", out);
    expect_usage_error("bench --accel nosuch --json " + out, "--accel", out);
    if (!glint::embree_available()) expect_usage_error("bench --accel embree --json " + out, "--accel embree", out);
    expect_usage_error("bench --threads 0 --json " + out, "--threads", out);
    expect_usage_error("bench --build 0 --json " + out, "--build", out);
    expect_usage_error("bench --scenes cover --repeat 0 --json " + out, "--repeat", out);
    expect_usage_error("bench --json /nonexistent/dir/b.json", "/nonexistent/dir/b.json", out);
}

TEST(Cli, RenderChoosesItsAccelerationStructureAndKernel) {
    std::string png = temp_path("accel.png");
    std::remove(png.c_str());
    expect_usage_error("render --scene cornell-box --width 16 --spp 1 --accel nosuch --out " + png, "--accel", png);
    GlintRun r = run_glint("render --scene cornell-box --width 16 --spp 1 --generic --out " + png);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.err.find("built-in BVH"), std::string::npos) << r.err;
    r = run_glint("render --scene cornell-box --width 16 --spp 1 --accel embree --out " + png);
    if (glint::embree_available()) {
        ASSERT_EQ(r.status, 0) << r.err;
        EXPECT_NE(r.err.find("Embree"), std::string::npos) << r.err;
    } else {
        EXPECT_EQ(r.status, 2) << r.err;
        EXPECT_NE(r.err.find("no Embree backend"), std::string::npos) << r.err;
    }
}

TEST(Cli, RenderChoosesItsEstimatorAndSampler) {
    std::string a = temp_path("est-books.pfm"), b = temp_path("est-nee.pfm"), c = temp_path("est-nee-sobol.pfm");
    std::string common = "render --scene cornell-box --width 24 --spp 4 --threads 2 ";
    GlintRun r = run_glint(common + "--integrator books --out " + a);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.err.find("books, random"), std::string::npos) << r.err;
    ASSERT_EQ(run_glint(common + "--out " + b).status, 0);  // nee is the default
    r = run_glint(common + "--sampler sobol --out " + c);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.err.find("nee, sobol"), std::string::npos) << r.err;
    EXPECT_NE(read_file(a), read_file(b));
    EXPECT_NE(read_file(b), read_file(c));
    std::string out = temp_path("est-bad.png");
    expect_usage_error(common + "--integrator whitted --out " + out, "--integrator: expected books or nee, got 'whitted'", out);
    expect_usage_error(common + "--sampler halton --out " + out, "--sampler: expected random or sobol, got 'halton'", out);
    expect_usage_error("bench --scenes cover --integrator nope --json " + out, "--integrator", out);
}

TEST(Cli, BenchErrorWritesRowsForEveryConfigurationAndChecksItsInput) {
    std::string csv = temp_path("error.csv"), cache = temp_path("error-cache");
    std::remove(csv.c_str());
    std::filesystem::remove_all(cache);
    GlintRun r = run_glint("bench error --scene cornell-box --width 16 --max-spp 4 --seeds 2 --reference-spp 64 --threads 2 "
                           "--cache-dir " + cache + " --csv " + csv);
    ASSERT_EQ(r.status, 0) << r.out << r.err;
    EXPECT_NE(r.out.find("reference: rendering 16x16 at 64 spp"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("slope mse/spp"), std::string::npos) << r.out;
    std::string text = read_file(csv);
    EXPECT_EQ(text.rfind("integrator,sampler,noise_threshold,spp,mean_spp,seconds,wall_seconds,mse,rmse,relmse,seeds\n", 0), 0u) << text;
    for (const char* row : {"books,random,0,1,1,", "books,random,0,4,4,", "books,sobol,0,2,2,", "nee,random,0,4,4,", "nee,sobol,0,1,1,"})
        EXPECT_NE(text.find(row), std::string::npos) << row << " in " << text;
    EXPECT_EQ(line_count(text), 1 + 4 * 3);
    // The reference is cached under a name that says how it was made, and found again.
    EXPECT_TRUE(exists(cache + "/reference-cornell-box-16x16-depth50-64spp-nee-sobol-seed1000003.pfm"));
    r = run_glint("bench error --scene cornell-box --width 16 --max-spp 2 --seeds 1 --reference-spp 64 --integrator nee "
                  "--sampler sobol --cache-dir " + cache + " --csv " + csv);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.out.find("(cached)"), std::string::npos) << r.out;
    EXPECT_EQ(line_count(read_file(csv)), 1 + 2);
    // With --noise-threshold, each configuration also runs adaptively: from 16 spp on, fewer samples on average.
    r = run_glint("bench error --scene cornell-box --width 16 --max-spp 64 --seeds 1 --reference-spp 64 --integrator nee "
                  "--sampler random --noise-threshold 0.3 --cache-dir " + cache + " --csv " + csv);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.out.find("nee random adaptive 0.3"), std::string::npos) << r.out;
    text = read_file(csv);
    EXPECT_EQ(line_count(text), 1 + 7 + 7);
    size_t at = text.find("nee,random,0.3,64,");
    ASSERT_NE(at, std::string::npos) << text;
    EXPECT_LT(std::stod(text.substr(at + std::string("nee,random,0.3,64,").size())), 64.0) << text;

    std::string out = temp_path("error-bad.csv");
    std::string base = "bench error --scene cornell-box --width 16 --csv " + out + " ";
    expect_usage_error(base + "--integrator nope", "--integrator", out);
    expect_usage_error(base + "--sampler nope", "--sampler", out);
    expect_usage_error(base + "--seeds 0", "--seeds", out);
    expect_usage_error(base + "--max-spp 0", "--max-spp", out);
    expect_usage_error(base + "--max-spp 4 --seconds 1", "one or the other", out);
    expect_usage_error(base + "--reference " + temp_path("no-such-ref.pfm"), "no-such-ref.pfm", out);
    expect_usage_error(base + "--plot " + temp_path("p.jpg"), "--plot", out);
    expect_usage_error(base + "--noise-threshold 0", "--noise-threshold", out);
    expect_usage_error("bench error --scene nosuch --csv " + out, "unknown scene 'nosuch'", out);
}

TEST(Cli, RenderSamplesAdaptivelyOrForATimeAndChecksThoseFlags) {
    std::string a = temp_path("adaptive1.pfm"), b = temp_path("adaptive2.pfm"), t = temp_path("timed.png");
    std::string common = "render --scene cornell-box --width 24 --spp 64 --noise-threshold 0.3 ";
    GlintRun r = run_glint(common + "--threads 1 --out " + a);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.err.find("pixels stopped below relative error 0.3"), std::string::npos) << r.err;
    ASSERT_EQ(run_glint(common + "--threads 2 --out " + b).status, 0);
    EXPECT_EQ(read_file(a), read_file(b));  // the pass schedule is fixed: any thread count, the same image
    std::remove(t.c_str());
    r = run_glint("render --scene cornell-box --width 24 --time 0.3 --out " + t);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.err.find("spp in the time given"), std::string::npos) << r.err;
    EXPECT_TRUE(exists(t));
    std::string out = temp_path("adaptive-bad.png");
    expect_usage_error("render --scene cornell-box --out " + out + " --noise-threshold 0", "--noise-threshold", out);
    expect_usage_error("render --scene cornell-box --out " + out + " --noise-threshold -1", "--noise-threshold", out);
    expect_usage_error("render --scene cornell-box --out " + out + " --time 0", "--time", out);
    expect_usage_error("render --scene cornell-box --out " + out + " --time nan", "--time", out);
}

namespace {

/// A scene whose group i places group i - 1 twice, `levels` groups deep: 2^(levels - 1) spheres from a few
/// kilobytes.
std::string doubling_scene(int levels) {
    std::string groups = R"({"name": "g0", "objects": [{"type": "sphere", "center": [0,0,0], "radius": 0.5, "material": 0}]})";
    for (int i = 1; i < levels; ++i)
        groups += ",\n{\"name\": \"g" + std::to_string(i) + "\", \"instances\": [{\"group\": \"g" + std::to_string(i - 1) +
                  "\", \"transform\": []}, {\"group\": \"g" + std::to_string(i - 1) + "\", \"transform\": [{\"translate\": [1,0,0]}]}]}";
    return R"({"camera": {"look_from": [0,0,5], "look_at": [0,0,0], "vfov": 40},
      "materials": [{"type": "lambertian", "albedo": [0.5,0.5,0.5]}],
      "groups": [)" + groups + "],\n\"instances\": [{\"group\": \"g" + std::to_string(levels - 1) + "\", \"transform\": []}]}";
}

#ifdef GLINT_SANITIZED
constexpr bool address_space_limits_work = false;  // AddressSanitizer reserves terabytes for its shadow memory
#else
constexpr bool address_space_limits_work = true;
#endif

/// Runs glint under a 6 GiB address-space limit (not under AddressSanitizer) and at most 60 s.
GlintRun run_limited(const std::string& args) {
    return run_glint(args, address_space_limits_work ? "ulimit -v 6291456; timeout 60" : "timeout 60");
}

/// `from_description`: refused before anything large is built, so within 30 s on any machine; a scene that
/// ends when memory runs out is bounded by run_limited's timeout alone (its status would then be 124).
void expect_refused(const std::string& args, const std::string& needle, bool from_description = true) {
    auto start = std::chrono::steady_clock::now();
    GlintRun r = run_limited(args);
    double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
    EXPECT_EQ(line_count(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << "stderr: " << r.err;
    EXPECT_EQ(r.err.find("terminate"), std::string::npos) << r.err;
    if (from_description) {
        EXPECT_LT(seconds, 30.0) << args;  // refused from the description, not after trying
    }
}

}  // namespace

TEST(Limits, ScenesThatExpandBeyondTheLimitsAreRefusedInOneLineUnderASixGigabyteLimit) {
    std::string out = temp_path("limits.png");
    std::remove(out.c_str());
    std::string bomb = temp_path("doubling27.json");
    write_file(bomb, doubling_scene(27));  // 2^26 instances from 3.5 KB
    EXPECT_LT(read_file(bomb).size(), 5000u);
    expect_refused("render --scene " + bomb + " --width 16 --spp 1 --out " + out,
                   "group 'g23' expands to 8,388,608 instances; at most 4,194,304 are allowed, see --max-instances");
    expect_refused("render --scene " + bomb + " --width 16 --spp 1 --max-instances 1000 --out " + out,
                   "group 'g10' expands to 1,024 instances; at most 1,000 are allowed");
    // With the limit raised, the same file ends in the same way once memory runs out: one line, not a crash.
    if (address_space_limits_work)
        expect_refused("render --scene " + bomb + " --width 16 --spp 1 --max-instances 100000000 --out " + out, "out of memory",
                       false);
    EXPECT_FALSE(exists(out));

    std::string cycle = temp_path("cycle.json");
    write_file(cycle, R"({"camera": {"look_from": [0,0,5], "look_at": [0,0,0], "vfov": 40},
      "materials": [{"type": "lambertian", "albedo": [0.5,0.5,0.5]}],
      "groups": [{"name": "a", "instances": [{"group": "b"}]}, {"name": "b", "instances": [{"group": "a"}],
                  "objects": [{"type": "sphere", "center": [0,0,0], "radius": 1, "material": 0}]}],
      "instances": [{"group": "a"}]})");
    expect_refused("render --scene " + cycle + " --out " + out, "instances itself");

    std::string deep = temp_path("deep.json");
    std::string chain = R"({"name": "d0", "objects": [{"type": "sphere", "center": [0,0,0], "radius": 1, "material": 0}]})";
    for (int i = 1; i < 200; ++i) chain += ",{\"name\": \"d" + std::to_string(i) + "\", \"instances\": [{\"group\": \"d" + std::to_string(i - 1) + "\"}]}";
    write_file(deep, R"({"camera": {"look_from": [0,0,5], "look_at": [0,0,0], "vfov": 40},
      "materials": [{"type": "lambertian", "albedo": [0.5,0.5,0.5]}], "groups": [)" + chain + R"(], "instances": [{"group": "d199"}]})");
    expect_refused("render --scene " + deep + " --out " + out, "nest deeper than 32 levels");

    // Planes placed many times: every ray would test each of them.
    std::string planes = R"({"name": "p0", "objects": [{"type": "plane", "point": [0,0,0], "normal": [0,1,0], "material": 0}]})";
    for (int i = 1; i < 14; ++i)
        planes += ",{\"name\": \"p" + std::to_string(i) + "\", \"instances\": [{\"group\": \"p" + std::to_string(i - 1) +
                  "\"}, {\"group\": \"p" + std::to_string(i - 1) + "\", \"transform\": [{\"translate\": [0,1,0]}]}]}";
    std::string plane_file = temp_path("planes.json");
    write_file(plane_file, R"({"camera": {"look_from": [0,0,5], "look_at": [0,0,0], "vfov": 40},
      "materials": [{"type": "lambertian", "albedo": [0.5,0.5,0.5]}], "groups": [)" + planes + R"(], "instances": [{"group": "p13"}]})");
    expect_refused("render --scene " + plane_file + " --out " + out, "planes; at most 4,096 are allowed");

    // Many objects: refused by --max-primitives (200,000 spheres against a limit of 100,000).
    std::string many = R"({"camera": {"look_from": [0,0,5], "look_at": [0,0,0], "vfov": 40},
      "materials": [{"type": "lambertian", "albedo": [0.5,0.5,0.5]}], "objects": [)";
    for (int i = 0; i < 200000; ++i)
        many += std::string(i ? "," : "") + "{\"type\":\"sphere\",\"center\":[" + std::to_string(i) + ",0,0],\"radius\":0.4,\"material\":0}";
    many += "]}";
    std::string many_file = temp_path("many.json");
    write_file(many_file, many);
    expect_refused("render --scene " + many_file + " --max-primitives 100000 --out " + out,
                   "objects stored to 200,000; at most 100,000 are allowed, see --max-primitives");
    EXPECT_FALSE(exists(out));
}

TEST(Limits, HostileTextureAndSceneFilesAreRefusedBeforeTheyAreRead) {
    std::string out = temp_path("limits-tex.png");
    std::remove(out.c_str());
    // A PNG whose header claims 60000 x 60000 pixels, and nothing after it.
    std::string huge = temp_path("huge.png");
    const unsigned char header[] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0, 0, 13, 'I', 'H', 'D', 'R',
                                    0, 0, 0xea, 0x60, 0, 0, 0xea, 0x60, 8, 2, 0, 0, 0, 0, 0, 0, 0};
    std::ofstream(huge, std::ios::binary).write(reinterpret_cast<const char*>(header), sizeof header);
    auto textured = [](const std::string& file) {
        return R"({"camera": {"look_from": [0,0,5], "look_at": [0,0,0], "vfov": 40},
          "textures": [{"type": "image", "file": ")" + file + R"("}],
          "materials": [{"type": "lambertian", "texture": 0}],
          "objects": [{"type": "sphere", "center": [0,0,0], "radius": 1, "material": 0}]})";
    };
    std::string huge_scene = temp_path("huge-texture.json"), zero_scene = temp_path("zero-texture.json");
    write_file(huge_scene, textured(huge));
    write_file(zero_scene, textured("/dev/zero"));
    expect_refused("render --scene " + huge_scene + " --out " + out, "image of 60000x60000 pixels; at most 67108864 pixels are allowed");
    expect_refused("render --scene " + zero_scene + " --out " + out, "/dev/zero: not a regular file");
    expect_refused("render --scene /dev/zero --out " + out, "/dev/zero: not a regular file, so not a scene file");
    EXPECT_FALSE(exists(out));
}

TEST(Cli, RenderWritesExrThatReadsBackEqualToThePfmOfTheSameRender) {
    std::string exr = temp_path("exr-out.exr"), half = temp_path("exr-half.exr"), pfm = temp_path("exr-out.pfm");
    for (const std::string& f : {exr, half, pfm}) std::remove(f.c_str());
    std::string common = "render --scene cornell-smoke --width 40 --height 30 --spp 6 --seed 5 --out ";
    ASSERT_EQ(run_glint(common + exr).status, 0);
    ASSERT_EQ(run_glint(common + half + " --half").status, 0);
    ASSERT_EQ(run_glint(common + pfm).status, 0);
    EXPECT_EQ(read_file(exr).substr(0, 4), std::string("\x76\x2f\x31\x01", 4));  // OpenEXR's magic number
    glint::Result<glint::FloatImage> a = glint::load_exr(exr), h = glint::load_exr(half), b = glint::load_pfm(pfm);
    ASSERT_TRUE(a.ok()) << a.error();
    ASSERT_TRUE(h.ok()) << h.error();
    ASSERT_TRUE(b.ok()) << b.error();
    EXPECT_EQ(a->width, 40);
    EXPECT_EQ(a->height, 30);
    EXPECT_EQ(a->rgb, b->rgb);  // float EXR: bit for bit
    ASSERT_EQ(h->rgb.size(), b->rgb.size());
    float worst = 0.0f, brightest = 0.0f;
    for (size_t i = 0; i < b->rgb.size(); ++i) {
        brightest = std::max(brightest, b->rgb[i]);
        if (b->rgb[i] > 1e-4f) worst = std::max(worst, std::fabs(h->rgb[i] - b->rgb[i]) / b->rgb[i]);
    }
    EXPECT_GT(brightest, 0.1f);  // a picture, not a black frame
    EXPECT_LE(worst, 1.0f / 1024.0f);  // half: 11 significant bits
    EXPECT_GT(read_file(exr).size(), read_file(half).size());
    // Bad input: --half without .exr, an unknown extension, an unreadable EXR.
    expect_usage_error(common + pfm + " --half", "--half: only for .exr output", pfm);
    expect_usage_error("render --scene cornell-box --out " + temp_path("x.tiff"), "unknown image extension (use .png, .exr or .pfm)",
                       temp_path("x.tiff"));
    write_file(temp_path("broken.exr"), "not an exr");
    glint::Result<glint::FloatImage> broken = glint::load_exr(temp_path("broken.exr"));
    ASSERT_FALSE(broken.ok());
    EXPECT_NE(broken.error().find("broken.exr: cannot read EXR"), std::string::npos) << broken.error();
}
