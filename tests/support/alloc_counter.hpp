// Counts every operator new in the process: a test binary that links alloc_counter.cpp replaces
// the global allocation functions, so "allocates nothing" can be asserted.
#pragma once

namespace moodcam::test {

// Allocations since the process started; take a difference around the code under test.
long allocationCount() noexcept;

} // namespace moodcam::test
