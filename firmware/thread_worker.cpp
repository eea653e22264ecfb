// The worker thread: one job at a time, handed over under a mutex (never taken on the frame
// path: post() only tries it).
#include "firmware/thread_worker.hpp"

namespace moodcam {

ThreadWorker::ThreadWorker() : thread_([this] { run(); }) {}

ThreadWorker::~ThreadWorker()
{
	{
		std::lock_guard<std::mutex> lock(mutex_);
		stop_ = true;
	}
	wake_.notify_one();
	thread_.join();
}

bool ThreadWorker::post(void (*job)(void *), void *arg) noexcept
{
	if (busy())
		return false;
	std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
	if (!lock.owns_lock() || job_)
		return false;
	job_ = job;
	arg_ = arg;
	busy_.store(true, std::memory_order_release);
	lock.unlock();
	wake_.notify_one();
	return true;
}

void ThreadWorker::wait() noexcept
{
	std::unique_lock<std::mutex> lock(mutex_);
	done_.wait(lock, [this] { return !job_; });
}

void ThreadWorker::run() noexcept
{
	std::unique_lock<std::mutex> lock(mutex_);
	for (;;) {
		wake_.wait(lock, [this] { return stop_ || job_; });
		if (!job_ && stop_)
			return;
		void (*job)(void *) = job_;
		void *arg = arg_;
		lock.unlock();
		job(arg);
		lock.lock();
		job_ = nullptr;
		busy_.store(false, std::memory_order_release);
		done_.notify_all();
	}
}

} // namespace moodcam
