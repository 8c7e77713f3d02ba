// Every input of the fuzzers' corpus (tests/fuzz/corpus/<target>/), seeds and the regression
// inputs of crashes found and fixed, through the same harness, so that a fix stays fixed in every
// build (and under the sanitizers, tools/test-sanitize) without clang or libFuzzer.
#include "tests/fuzz/harness.h"
#include <gtest/gtest.h>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace fs = std::filesystem;

TEST(Fuzz, EveryCorpusInputIsRefusedOrRead) {
    sc::fuzz::prepare();
    fs::path root = fs::path(SLICECAST_SOURCE_DIR) / "tests/fuzz/corpus";
    size_t inputs = 0;
    for (const auto& t : sc::fuzz::targets()) {
        fs::path dir = root / t.name;
        ASSERT_TRUE(fs::is_directory(dir)) << dir << ": every target keeps a seed corpus";
        size_t here = 0;
        for (const auto& e : fs::directory_iterator(dir)) {
            std::ifstream f(e.path(), std::ios::binary);
            std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
            SCOPED_TRACE(e.path().string());
            // A UserError is swallowed by the harness; any other exception fails here, and a
            // memory error fails the sanitizer build.
            EXPECT_NO_THROW(t.run(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()));
            ++here;
        }
        EXPECT_GT(here, 0u) << dir;
        inputs += here;
    }
    EXPECT_GT(inputs, sc::fuzz::targets().size());
    // And the converse: CMakeLists.txt and tools/fuzz build one fuzzer per corpus folder, so each
    // folder must name a harness target.
    for (const auto& e : fs::directory_iterator(root)) {
        bool known = false;
        for (const auto& t : sc::fuzz::targets()) known |= t.name == e.path().filename().string();
        EXPECT_TRUE(known) << e.path() << ": a corpus folder without a harness target";
    }
}
