// ellipack — accuracy/cost study of the contact kernel against the independent oracle.
//
//   ellipack_accuracy [pairs=10000] [seed=20261213]
//
// Prints the markdown table of doc/kernel.md: for each preset, cold and warm
// (warm normal = Exact solution one small time step earlier, see PairSet.hpp):
// median and 99.9th percentile of the depth error and contact-point error
// (relative to the smaller semi-axis), of the normal angle [rad], mean and max
// iterations, statuses, and the mean time per solve.
#include "PairSet.hpp"

#include <algorithm>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <string>

using namespace ellipack::bench;

namespace {

struct Ref {
	Vec3d       n, point;
	long double dist;
};

double pct(std::vector<double> v, double q)
{
	if (v.empty()) return 0;
	std::sort(v.begin(), v.end());
	const size_t i = std::min(v.size() - 1, size_t(q * double(v.size() - 1) + 0.5));
	return v[i];
}

} // namespace

int main(int argc, char** argv)
{
	const int           N    = argc > 1 ? std::atoi(argv[1]) : 10000;
	const unsigned long seed = argc > 2 ? std::strtoul(argv[2], nullptr, 10) : 20261213UL;
	const auto          P    = makePairs(N, seed);
	const auto          W    = warmNormals(P);

	// oracle references (long double, independent code)
	std::vector<Ref> R(N);
	double           worstOracleStationarity = 0;
	for (int k = 0; k < N; ++k) {
		using LD = long double;
		oracle::Solver<LD> S(oracle::fromKernel<LD>(P[k].e1), oracle::fromKernel<LD>(P[k].e2));
		S.gridN = 3000;
		const auto r = S.solve();
		for (int i = 0; i < 3; ++i) {
			R[k].n[i]     = double(r.n[i]);
			R[k].point[i] = double((r.p1[i] + r.p2[i]) / 2);
		}
		R[k].dist               = r.dist;
		worstOracleStationarity = std::max(worstOracleStationarity, double(r.stationarity) / P[k].Lref);
	}

	std::printf("Pairs: %d (seed %lu), aspect ratios 1/10..10 (prolate, oblate, triaxial), size ratio 1..10, overlap 1e-4..1e-1 of Lref.\n", N,
	            seed);
	std::printf("Oracle: worst stationarity residual |P(p2-p1)|/Lref = %.2e.\n\n", worstOracleStationarity);
	std::printf("| preset | start | depth err/Lref median | depth err/Lref p99.9 | depth err/Lref max | normal angle median [rad] | "
	            "normal angle p99.9 [rad] | point err/Lref median | point err/Lref p99.9 | mean iter | max iter | not converged | "
	            "CPU time/solve [ns] |\n");
	std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
	const char* names[] = { "Fast", "Balanced", "Exact" };
	for (int pi = 0; pi < 3; ++pi)
		for (int warm = 0; warm <= 1; ++warm) {
			auto o             = ContactOptions<double>::preset(Accuracy(pi));
			o.separationMargin = std::numeric_limits<double>::infinity(); // converge even if a pair is apart
			std::vector<double> ed, ea, ep;
			long                iters = 0, maxIt = 0, notConv = 0;
			for (int k = 0; k < N; ++k) {
				const auto r = contactEllipsoidEllipsoid(P[k].e1, P[k].e2, o, warm ? &W[k] : nullptr);
				ed.push_back(double(std::abs((long double)r.distance - R[k].dist)) / P[k].Lref);
				ea.push_back(std::atan2(r.normal_W.cross(R[k].n).norm(), r.normal_W.dot(R[k].n)));
				ep.push_back((r.point_W - R[k].point).norm() / P[k].Lref);
				iters += r.iterations;
				maxIt = std::max<long>(maxIt, r.iterations);
				notConv += (r.status != ContactStatus::Converged);
			}
			// timing: process CPU time (robust on a shared machine), repeat the whole set until >= 0.3 s
			double        sink = 0;
			long          reps = 0;
			const std::clock_t t0 = std::clock();
			double        el   = 0;
			do {
				for (int k = 0; k < N; ++k) sink += contactEllipsoidEllipsoid(P[k].e1, P[k].e2, o, warm ? &W[k] : nullptr).distance;
				++reps;
				el = double(std::clock() - t0) / CLOCKS_PER_SEC;
			} while (el < 0.3);
			const double ns = el / double(reps * N) * 1e9;
			std::printf("| %s | %s | %.1e | %.1e | %.1e | %.1e | %.1e | %.1e | %.1e | %.2f | %ld | %ld | %.0f |%s\n", names[pi], warm ? "warm" : "cold",
			            pct(ed, 0.5), pct(ed, 0.999), pct(ed, 1.0), pct(ea, 0.5), pct(ea, 0.999), pct(ep, 0.5), pct(ep, 0.999), double(iters) / N,
			            maxIt, notConv, ns, sink == 12345.678 ? " " : "");
		}
	return 0;
}
