// ellipack — cost of the Hertz radii of a contact (kernel/Hertz.hpp), against a cold
// contact solve of the same pairs (the Ig2 functors pay the former once per contact
// creation with law='hertz', the latter every step).
//   ellipack_bench_hertz --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include "PairSet.hpp"
#include "pkg/ellipsoid/kernel/Hertz.hpp"

#include <benchmark/benchmark.h>

using namespace ellipack::bench;

namespace {

struct Pool {
	std::vector<StudyPair> P;
	std::vector<Vec3d>     N; // contact normals (of the configuration one step earlier)
	Pool() : P(makePairs(1024)), N(warmNormals(P)) {}
};
const Pool& pool()
{
	static const Pool p;
	return p;
}

void BM_HertzEllipsoidEllipsoid(benchmark::State& st)
{
	const auto& p  = pool();
	size_t      k  = 0;
	long        it = 0;
	for (auto _ : st) {
		const size_t i = k++ & 1023;
		const auto   h = hertzEllipsoidEllipsoid(p.P[i].e1, p.P[i].e2, p.N[i]);
		it += h.contact.iterations;
		benchmark::DoNotOptimize(h);
	}
	st.counters["B/A solves"] = benchmark::Counter(double(it), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_HertzEllipsoidEllipsoid);

void BM_HertzEllipsoidPlane(benchmark::State& st)
{
	const auto& p = pool();
	size_t      k = 0;
	for (auto _ : st) {
		const size_t i = k++ & 1023;
		benchmark::DoNotOptimize(hertzEllipsoidPlane(p.P[i].e2, p.N[i]));
	}
}
BENCHMARK(BM_HertzEllipsoidPlane);

void BM_ContactColdBalanced(benchmark::State& st)
{
	const auto& p = pool();
	const auto  o = ContactOptions<double>::preset(Accuracy::Balanced);
	size_t      k = 0;
	for (auto _ : st) {
		const size_t i = k++ & 1023;
		benchmark::DoNotOptimize(contactEllipsoidEllipsoid(p.P[i].e1, p.P[i].e2, o, static_cast<const Vec3d*>(nullptr)));
	}
}
BENCHMARK(BM_ContactColdBalanced);

} // namespace

BENCHMARK_MAIN();
