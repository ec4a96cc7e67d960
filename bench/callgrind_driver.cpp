// ellipack — fixed number of solves for a stable instruction count under callgrind.
//   valgrind --tool=callgrind --collect-atstart=no --toggle-collect='runSolves*' \
//            ./ellipack_callgrind <preset 0|1|2> <warm 0|1|2> <solves> [prepared 0|1]
// (warm 1: normal one violent step earlier; 2: the pair at rest, its own normal)
// (prepared: toggle on 'runSolvesPrepared*' instead)
// Instructions per solve = Ir of runSolves / solves (setup excluded by the toggle).
#include "PairSet.hpp"

#include <cstdio>
#include <cstdlib>

using namespace ellipack::bench;

extern "C" __attribute__((noinline)) double runSolves(const StudyPair* P, const Vec3d* W, int nPairs, long solves, int preset, int warm)
{
	const auto o   = ContactOptions<double>::preset(Accuracy(preset));
	double     acc = 0;
	for (long s = 0; s < solves; ++s) {
		const int i = int(s % nPairs);
		acc += contactEllipsoidEllipsoid(P[i].e1, P[i].e2, o, warm ? &W[i] : nullptr).distance;
	}
	return acc;
}

extern "C" __attribute__((noinline)) double runSolvesPrepared(const StudyPair* P, const PreparedEllipsoid<double>* A, const PreparedEllipsoid<double>* B,
                                                              const Vec3d* W, int nPairs, long solves, int preset, int warm)
{
	const auto o   = ContactOptions<double>::preset(Accuracy(preset));
	double     acc = 0;
	for (long s = 0; s < solves; ++s) {
		const int i = int(s % nPairs);
		acc += contactEllipsoidEllipsoid(P[i].e1.c_W, A[i], P[i].e2.c_W, B[i], o, warm ? &W[i] : nullptr).distance;
	}
	return acc;
}

int main(int argc, char** argv)
{
	const int  preset = argc > 1 ? std::atoi(argv[1]) : 1;
	const int  warm   = argc > 2 ? std::atoi(argv[2]) : 1;
	const long solves = argc > 3 ? std::atol(argv[3]) : 10000;
	const auto P      = makePairs(1024);
	const auto W      = warm == 2 ? restNormals(P) : warmNormals(P);
	const bool prepared = argc > 4 && std::atoi(argv[4]) != 0;
	if (prepared) { // bodies prepared once (outside the measured function)
		std::vector<PreparedEllipsoid<double>> A, B;
		for (const auto& p : P) {
			A.push_back(prepare(p.e1));
			B.push_back(prepare(p.e2));
		}
		std::printf("%.17g\n", runSolvesPrepared(P.data(), A.data(), B.data(), W.data(), int(P.size()), solves, preset, warm));
	} else
		std::printf("%.17g\n", runSolves(P.data(), W.data(), int(P.size()), solves, preset, warm));
	return 0;
}
