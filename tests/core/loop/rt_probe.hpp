#pragma once
// The probes of the real-time rules, shared by the allocation tests of the
// loop (tests/core/loop/loop_allocation_test.cpp) and of the SocketCAN backend:
// calls made by a thread flagged with t_is_loop_thread are counted:
//  - heap allocations: the global operator new/delete are replaced (and,
//    outside sanitizer builds, malloc & co.);
//  - mutex locks: pthread_mutex_lock is interposed (outside sanitizer builds);
//  - system calls: InstallSyscallTrap() puts a seccomp filter on the calling
//    thread that traps (and counts) every syscall not allowed (x86-64,
//    outside sanitizer builds).
// It defines the replacements, so include it in exactly one translation unit
// of a test binary.

#include <dlfcn.h>
#include <pthread.h>

#include <array>
#include <atomic>
#include <initializer_list>
#include <chrono>
#include <cstdlib>
#include <new>
#include <thread>

#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
#define MECANUMD_SANITIZER_BUILD 1
#else
#define MECANUMD_SANITIZER_BUILD 0
#endif

#if !MECANUMD_SANITIZER_BUILD && defined(__x86_64__)
#define MECANUMD_SECCOMP_CHECK 1
#include <linux/audit.h>
#include <linux/filter.h>
#include <linux/seccomp.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <ucontext.h>
#include <cerrno>
#include <cstddef>
#else
#define MECANUMD_SECCOMP_CHECK 0
#endif

namespace {

thread_local bool t_is_loop_thread = false;
std::atomic<std::uint64_t> g_loop_allocations{0};
std::atomic<std::uint64_t> g_loop_mutex_locks{0};
std::atomic<std::uint64_t> g_loop_syscalls{0};
std::atomic<long> g_first_syscall{-1};

void CountAllocation() {
  if (t_is_loop_thread) g_loop_allocations.fetch_add(1, std::memory_order_relaxed);
}

void* CountedAlloc(std::size_t size) {
  CountAllocation();
  void* p = std::malloc(size == 0 ? 1 : size);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}

void* CountedAlignedAlloc(std::size_t size, std::align_val_t align) {
  CountAllocation();
  void* p = nullptr;
  const auto a = static_cast<std::size_t>(align);
  if (posix_memalign(&p, a < sizeof(void*) ? sizeof(void*) : a, size == 0 ? 1 : size) != 0) throw std::bad_alloc();
  return p;
}

}  // namespace

void* operator new(std::size_t size) { return CountedAlloc(size); }
void* operator new[](std::size_t size) { return CountedAlloc(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  CountAllocation();
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  CountAllocation();
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new(std::size_t size, std::align_val_t align) { return CountedAlignedAlloc(size, align); }
void* operator new[](std::size_t size, std::align_val_t align) { return CountedAlignedAlloc(size, align); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

#if !MECANUMD_SANITIZER_BUILD
// glibc's own entry points, so that plain malloc calls are counted too.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t size) {
  CountAllocation();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  CountAllocation();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  CountAllocation();
  return __libc_realloc(p, size);
}
void free(void* p) { __libc_free(p); }
int posix_memalign(void** out, std::size_t align, std::size_t size) {
  CountAllocation();
  *out = __libc_memalign(align, size);
  return *out == nullptr ? ENOMEM : 0;
}

int pthread_mutex_lock(pthread_mutex_t* mutex) {
  using LockFn = int (*)(pthread_mutex_t*);
  static const auto real = reinterpret_cast<LockFn>(dlsym(RTLD_NEXT, "pthread_mutex_lock"));
  if (t_is_loop_thread) g_loop_mutex_locks.fetch_add(1, std::memory_order_relaxed);
  return real(mutex);
}
}  // extern "C"
#endif

#if MECANUMD_SECCOMP_CHECK
namespace {

void OnSigsys(int, siginfo_t* info, void* context) {
  // Only while the thread runs cycles: thread exit may map memory and
  // that is not the loop's business.
  if (t_is_loop_thread) {
    g_loop_syscalls.fetch_add(1, std::memory_order_relaxed);
    long expected = -1;
    g_first_syscall.compare_exchange_strong(expected, info->si_syscall);
  }
  // The trapped call "fails" with ENOSYS and the thread goes on.
  static_cast<ucontext_t*>(context)->uc_mcontext.gregs[REG_RAX] = -ENOSYS;
}

// Traps every syscall of the calling thread except `allowed`, the handler's
// rt_sigreturn and the few that thread exit needs.
bool InstallSyscallTrap(std::initializer_list<long> allowed) {
  struct sigaction action {};
  action.sa_sigaction = OnSigsys;
  action.sa_flags = SA_SIGINFO;
  if (sigaction(SIGSYS, &action, nullptr) != 0) return false;
  const long always[] = {SYS_rt_sigreturn, SYS_exit, SYS_exit_group, SYS_madvise, SYS_munmap, SYS_rt_sigprocmask};
  std::array<sock_filter, 64> filter{};
  std::size_t n = 0;
  filter[n++] = BPF_STMT(BPF_LD | BPF_W | BPF_ABS, static_cast<unsigned>(offsetof(seccomp_data, arch)));
  filter[n++] = BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, AUDIT_ARCH_X86_64, 1, 0);
  filter[n++] = BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW);
  filter[n++] = BPF_STMT(BPF_LD | BPF_W | BPF_ABS, static_cast<unsigned>(offsetof(seccomp_data, nr)));
  const std::size_t checks = allowed.size() + std::size(always);
  if (checks + 6 > filter.size()) return false;
  std::size_t k = 0;
  const auto allow = [&](long nr) {
    // Jump over the remaining checks and the TRAP to the final ALLOW.
    const auto jump = static_cast<unsigned char>(checks - k);
    filter[n++] = BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, static_cast<unsigned>(nr), jump, 0);
    ++k;
  };
  for (long nr : allowed) allow(nr);
  for (long nr : always) allow(nr);
  filter[n++] = BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_TRAP);
  filter[n++] = BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW);
  sock_fprog program{static_cast<unsigned short>(n), filter.data()};
  if (prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0) return false;
  return prctl(PR_SET_SECCOMP, SECCOMP_MODE_FILTER, &program) == 0;
}

}  // namespace
#endif
