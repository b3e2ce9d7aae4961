"""Run the generator benchmark (same as ``generator bench``): python benchmarks/bench_generator.py [--quick]"""
import sys

from generator.bench import main

sys.exit(main(sys.argv[1:]))
