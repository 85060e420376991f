#include <gtest/gtest.h>

#include <sys/stat.h>
#include <cerrno>

#include "headbooth/pipeline/export/atomic_file.h"
#include "headbooth/pipeline/export/gltf.h"
#include "synthetic_head.h"
#include "test_util.h"

using namespace headbooth;
using namespace headbooth::pipeline::exporter;
namespace fs = std::filesystem;

namespace {

// Writes up to `budget` bytes, then fails with ENOSPC like a full file system.
FileOps diskWithRoom(std::size_t budget) {
    FileOps ops = systemFileOps();
    auto left = std::make_shared<std::size_t>(budget);
    ops.write = [left, real = ops.write](int fd, const void* data, std::size_t size) -> long {
        if (*left == 0) {
            errno = ENOSPC;
            return -1;
        }
        const std::size_t n = std::min(size, *left);
        const long w = real(fd, data, n);
        if (w > 0) *left -= static_cast<std::size_t>(w);
        return w;
    };
    return ops;
}

std::string slurp(const fs::path& p) {
    const auto b = test::readBytes(p);
    return {b.begin(), b.end()};
}

}  // namespace

TEST(AtomicFile, WritesAndReplaces) {
    const auto dir = test::scratchDir("atomic_ok");
    const auto path = (dir / "a.txt").string();
    ASSERT_TRUE(writeFileAtomically(path, std::string("first")).ok());
    ASSERT_TRUE(writeFileAtomically(path, std::string("second")).ok());
    EXPECT_EQ(slurp(path), "second");
    EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator{}), 1);
    struct stat st {};
    ASSERT_EQ(::stat(path.c_str(), &st), 0);
    EXPECT_NE(st.st_mode & S_IRGRP, 0u) << "not left at mkstemp's 0600";
}

TEST(AtomicFile, DiskFullKeepsOldFileAndLeavesNoTemporary) {
    const auto dir = test::scratchDir("atomic_full");
    const auto path = (dir / "head.glb").string();
    ASSERT_TRUE(writeFileAtomically(path, std::string("old complete file")).ok());
    const auto head = test::syntheticHead(256);
    auto r = writeGlb(path, head, {}, diskWithRoom(100000));
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::DiskFull) << r.error().message;
    EXPECT_NE(r.error().message.find(path), std::string::npos);
    EXPECT_EQ(slurp(path), "old complete file") << "a reader must never see half a file";
    EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator{}), 1);

    fs::remove(path);
    r = writeGlb(path, head, {}, diskWithRoom(0));
    EXPECT_EQ(r.error().code, Errc::DiskFull);
    EXPECT_TRUE(fs::is_empty(dir));
}

TEST(AtomicFile, FsyncAndRenameFailuresAreErrors) {
    const auto dir = test::scratchDir("atomic_fsync");
    const auto path = (dir / "x.bin").string();
    FileOps ops = systemFileOps();
    ops.fsync = [](int) {
        errno = EIO;
        return -1;
    };
    auto r = writeFileAtomically(path, std::string("data"), ops);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::WriteFailed);
    EXPECT_TRUE(fs::is_empty(dir));
    ops = systemFileOps();
    ops.rename = [](const char*, const char*) {
        errno = EXDEV;
        return -1;
    };
    r = writeFileAtomically(path, std::string("data"), ops);
    ASSERT_FALSE(r.ok());
    EXPECT_TRUE(fs::is_empty(dir));
}

TEST(AtomicFile, UnwritableDirectoryIsNotWritable) {
    const auto dir = test::scratchDir("atomic_ro");
    auto r = writeFileAtomically((dir / "no/such/dir/head.glb").string(), std::string("x"));
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::NotWritable) << r.error().message;
    // A read-only directory (root ignores permission bits, so use a file as "directory" too).
    std::ofstream(dir / "plainfile") << "x";
    r = writeFileAtomically((dir / "plainfile" / "head.glb").string(), std::string("x"));
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::NotWritable) << r.error().message;
}

TEST(AtomicFile, SetCommitsAllOrNothing) {
    const auto dir = test::scratchDir("atomic_set");
    {
        AtomicFileSet set;
        ASSERT_TRUE(set.add((dir / "a").string(), std::string("A")).ok());
        ASSERT_TRUE(set.add((dir / "b").string(), std::string("B")).ok());
        // Destroyed without commit: nothing appears.
    }
    EXPECT_TRUE(fs::is_empty(dir));
    AtomicFileSet set;
    ASSERT_TRUE(set.add((dir / "a").string(), std::string("A")).ok());
    ASSERT_TRUE(set.add((dir / "b").string(), std::string("B")).ok());
    ASSERT_TRUE(set.commit().ok());
    EXPECT_EQ(slurp(dir / "a"), "A");
    EXPECT_EQ(slurp(dir / "b"), "B");
}
