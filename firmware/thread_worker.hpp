// A Worker (core/pipeline/worker.hpp) on a thread of its own, started once and joined on destruction.
#pragma once

#include "core/pipeline/worker.hpp"

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

namespace moodcam {

class ThreadWorker final : public Worker
{
public:
	ThreadWorker();
	~ThreadWorker() override;
	ThreadWorker(const ThreadWorker &) = delete;
	ThreadWorker &operator=(const ThreadWorker &) = delete;

	bool post(void (*job)(void *), void *arg) noexcept override;
	bool busy() const noexcept override { return busy_.load(std::memory_order_acquire); }
	void wait() noexcept override;

private:
	void run() noexcept;

	std::mutex mutex_;
	std::condition_variable wake_, done_;
	void (*job_)(void *) = nullptr;
	void *arg_ = nullptr;
	bool stop_ = false;
	std::atomic<bool> busy_ { false };
	std::thread thread_;
};

} // namespace moodcam
