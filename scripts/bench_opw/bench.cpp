// Side-by-side timing of opw_kinematics 0.5.5 (issue 19 item 6) against
// `cargo bench -p uv_kinematics`: FK and all-solutions IK of the KR210 R2700-2 at the
// bench's joint vector. This harness is ours; opw_kinematics itself is not in the
// repository: fetch its tag 0.5.5 (github.com/Jmeyer1292/opw_kinematics) and point
// OPW_INCLUDE at its include/ (scripts/bench_opw/run.sh).
//
// The result is read through a reference (an empty asm statement that takes its address),
// as the Rust bench reads its result, so that neither side times a copy of its result.
#include <opw_kinematics/opw_kinematics.h>
#include <opw_kinematics/opw_utilities.h>

#include <chrono>
#include <cmath>
#include <cstdio>

template <class T>
inline void keep(const T& v) {
  asm volatile("" : : "g"(&v) : "memory");
}

int main() {
  // KR210 R2700-2 in opw's parameters (its KUKA example's offsets and signs)
  opw_kinematics::Parameters<double> p;
  p.a1 = 0.330;
  p.a2 = -0.115;
  p.b = 0.0;
  p.c1 = 0.645;
  p.c2 = 1.150;
  p.c3 = 1.220;
  p.c4 = 0.215;
  p.offsets[1] = -M_PI / 2.0;
  p.sign_corrections[0] = -1;
  p.sign_corrections[3] = -1;
  p.sign_corrections[5] = -1;
  // the joint vector of crates/uv_kinematics/benches/kinematics.rs, degrees
  std::array<double, 6> q = {10, -80, 100, 20, 45, -30};
  for (auto& x : q) x *= M_PI / 180.0;
  auto pose = opw_kinematics::forward(p, q);
  auto solutions = opw_kinematics::inverse(p, pose);
  int valid = 0;
  for (auto& s : solutions) valid += opw_kinematics::isValid(s);
  std::printf("valid solutions: %d\n", valid);
  for (int rep = 0; rep < 5; ++rep) {
    const int n = 5000000;
    auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < n; ++i) {
      asm volatile("" : "+g"(q[0]));
      auto f = opw_kinematics::forward(p, q);
      keep(f);
    }
    auto t1 = std::chrono::steady_clock::now();
    for (int i = 0; i < n; ++i) {
      asm volatile("" : : "g"(&pose) : "memory");
      auto s = opw_kinematics::inverse(p, pose);
      keep(s);
    }
    auto t2 = std::chrono::steady_clock::now();
    std::printf("opw fk %.1f ns  ik %.1f ns\n",
                std::chrono::duration<double, std::nano>(t1 - t0).count() / n,
                std::chrono::duration<double, std::nano>(t2 - t1).count() / n);
  }
}
