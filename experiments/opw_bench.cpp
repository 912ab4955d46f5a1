// The opw_kinematics baseline of experiments/bench_kinematics.py --opw PATH (issue 17): PATH N
// solves N random poses of the KUKA KR6 R700 sixx (opw's own parameter set, the arm of the
// library's kuka_kr6_r700_sixx) with all 8 solutions and its validity check, one thread, five
// times, and prints the best of the five elapsed times last (in seconds; the Python side's rows
// are best-of too). The poses come from opw's forward() of uniform random joints in [-pi, pi)
// (seeded), made before the clock starts; the solutions are summed so that the optimiser keeps
// them.
//
// Build (opw_kinematics is header-only; Eigen 3 from any install, e.g. casadi's wheel ships it):
//   g++ -O3 -march=native -DNDEBUG -std=c++17 -I OPW/include -I EIGEN3 experiments/opw_bench.cpp -o opw_bench
// where OPW is a checkout of https://github.com/Jmeyer1292/opw_kinematics (measured at 0.5.5,
// 8a32bda) and EIGEN3 holds Eigen/Dense (.venv/lib/python3.11/site-packages/casadi/include/eigen3).
#include <chrono>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "opw_kinematics/opw_kinematics.h"
#include "opw_kinematics/opw_parameters_examples.h"
#include "opw_kinematics/opw_utilities.h"

int main(int argc, char** argv)
{
  const std::size_t n = argc > 1 ? std::stoul(argv[1]) : 1000000;
  const auto robot = opw_kinematics::makeKukaKR6_R700_sixx<double>();
  std::mt19937_64 rng(0);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI);
  std::vector<opw_kinematics::Transform<double>> poses(n);
  for (auto& pose : poses)
  {
    std::array<double, 6> q;
    for (auto& v : q)
      v = angle(rng);
    pose = opw_kinematics::forward(robot, q);
  }
  std::size_t valid = 0;
  double sum = 0.0, best = 1e300;
  for (int round = 0; round < 5; ++round)
  {
    valid = 0;
    sum = 0.0;
    const auto t0 = std::chrono::steady_clock::now();
    for (const auto& pose : poses)
    {
      const auto sols = opw_kinematics::inverse(robot, pose);
      for (const auto& s : sols)
        if (opw_kinematics::isValid(s))
        {
          ++valid;
          sum += s[0] + s[5];
        }
    }
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    best = dt < best ? dt : best;
  }
  std::printf("%zu poses, %zu valid solutions (checksum %.6f)\nbest of 5, s: %.6f\n", n, valid, sum, best);
  return 0;
}
