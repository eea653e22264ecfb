// Work a stage hands off its frame thread (the appearance solve: ~100 ms once per person, which
// would hold up every frame behind it). core/ has no threads of its own; the firmware gives the
// stage a Worker that runs on one (firmware/thread_worker.hpp).
#pragma once

namespace moodcam {

class Worker
{
public:
	virtual ~Worker() = default;
	// Runs job(arg) on the worker's thread. False (and nothing runs) while an earlier job runs.
	// The caller keeps arg alive and does not touch what the job uses until busy() is false.
	virtual bool post(void (*job)(void *), void *arg) noexcept = 0;
	// Whether a job posted is still running (acquire: what it wrote is seen once this is false).
	virtual bool busy() const noexcept = 0;
	// Blocks until no job runs. For configure() and shutdown, never on the frame path.
	virtual void wait() noexcept = 0;
};

} // namespace moodcam
