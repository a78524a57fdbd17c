// The retry of a mesh and its points until both come from one revision: how often it reads, and
// what it returns when the reads fail or never agree.
#include "client/revision_retry.h"

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace disktune::cli {
namespace {

using ::testing::HasSubstr;

TEST(RevisionRetryTest, AgreeingReadsAreReadOnce) {
  int reads = 0;
  const grpc::Status status = RetryUntilOneRevision([&](bool* same_revision) {
    ++reads;
    *same_revision = true;
    return grpc::Status::OK;
  });
  EXPECT_TRUE(status.ok());
  EXPECT_EQ(reads, 1);
}

TEST(RevisionRetryTest, ReadsAgainUntilTheRevisionsAgree) {
  int reads = 0;
  const grpc::Status status = RetryUntilOneRevision([&](bool* same_revision) {
    *same_revision = ++reads == kRevisionAttempts;
    return grpc::Status::OK;
  });
  EXPECT_TRUE(status.ok());
  EXPECT_EQ(reads, kRevisionAttempts);
}

TEST(RevisionRetryTest, GivesUpWithAbortedAfterTheAttempts) {
  int reads = 0;
  const grpc::Status status = RetryUntilOneRevision([&](bool* same_revision) {
    ++reads;
    *same_revision = false;
    return grpc::Status::OK;
  });
  EXPECT_EQ(status.error_code(), grpc::StatusCode::ABORTED);
  EXPECT_THAT(status.error_message(), HasSubstr("the session kept changing"));
  EXPECT_EQ(reads, kRevisionAttempts);
  EXPECT_EQ(kRevisionAttempts, 3);

  reads = 0;
  RetryUntilOneRevision(
      [&](bool* same_revision) {
        ++reads;
        return grpc::Status::OK;  // *same_revision left false
      },
      5);
  EXPECT_EQ(reads, 5);
}

TEST(RevisionRetryTest, AFailedReadEndsItWithItsStatus) {
  int reads = 0;
  const grpc::Status status = RetryUntilOneRevision([&](bool* same_revision) {
    ++reads;
    *same_revision = true;  // a failed read's agreement does not count
    return grpc::Status(grpc::StatusCode::NOT_FOUND, "no session");
  });
  EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(status.error_message(), "no session");
  EXPECT_EQ(reads, 1);
}

}  // namespace
}  // namespace disktune::cli
