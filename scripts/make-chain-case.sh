#!/usr/bin/env bash
# Writes a case file (docs/case-format.md) with a sparse_state_space plant: the damped
# mass-spring chain of models::mass_spring_chain (unit masses and springs, Rayleigh damping
# alpha = beta = 0.02; force on the free mass, its velocity measured) with the order-3 passive
# low-pass controller of the `large` suite (order 3 unless ORDER is given:
# models::passive_lowpass_controller(ORDER, 0.5, 0.5, 5)), in classical negative feedback. The
# chain is built here from its definition, independently of the C++ generator; tests/problems
# compare the two.
# Usage: scripts/make-chain-case.sh STATES [ORDER] > FILE.json   (STATES even, >= 4; ORDER >= 1)
set -euo pipefail
n=${1:?usage: make-chain-case.sh STATES [ORDER]}
order=${2:-3}
if ! [[ $n =~ ^[0-9]+$ ]] || (( n < 4 || n % 2 != 0 )); then
  echo "make-chain-case.sh: STATES must be an even number >= 4, got '$n'" >&2
  exit 2
fi
if ! [[ $order =~ ^[0-9]+$ ]] || (( order < 1 )); then
  echo "make-chain-case.sh: ORDER must be an integer >= 1, got '$order'" >&2
  exit 2
fi
awk -v n="$n" -v order="$order" 'BEGIN {
  k = n / 2; alpha = 0.02; beta = 0.02
  if (order == 3) printf "{\n  \"name\": \"chain-%d\",\n", n
  else printf "{\n  \"name\": \"chain-%d-order-%d\",\n", n, order
  printf "  \"description\": \"Damped chain of %d unit masses (%d states, sparse) with an order-%d passive low-pass controller (scripts/make-chain-case.sh)\",\n", k, n, order
  printf "  \"plant\": {\n    \"type\": \"sparse_state_space\",\n"
  printf "    \"states\": %d, \"inputs\": 1, \"outputs\": 1,\n    \"A\": [\n", n
  sep = ""
  for (i = 0; i < k; ++i) {
    # q_i'"'"' = v_i; v_i'"'"' = -(K q)_i - alpha v_i - beta (K v)_i, K = tridiag(-1, 2, -1), K(k-1,k-1) = 1
    d = (i == k - 1) ? 1 : 2
    printf "%s      [%d, %d, 1]", sep, i, k + i; sep = ",\n"
    printf "%s      [%d, %d, %.17g]", sep, k + i, i, -d
    printf "%s      [%d, %d, %.17g]", sep, k + i, k + i, -alpha - beta * d
    if (i > 0) {
      printf "%s      [%d, %d, 1]", sep, k + i, i - 1
      printf "%s      [%d, %d, %.17g]", sep, k + i, k + i - 1, beta
    }
    if (i + 1 < k) {
      printf "%s      [%d, %d, 1]", sep, k + i, i + 1
      printf "%s      [%d, %d, %.17g]", sep, k + i, k + i + 1, beta
    }
  }
  printf "\n    ],\n    \"B\": [[%d, 0, 1]],\n    \"C\": [[0, %d, 1]]\n  },\n", n - 1, n - 1
  # K(s) = sum_i g / (order (tau_i s + 1)), tau log-spaced in [0.5, 5] s, g = 0.5 (modal form).
  g = 0.5
  for (i = 0; i < order; ++i) tau[i] = 0.5 * exp(log(10) * (order == 1 ? 0 : i / (order - 1)))
  printf "  \"controller\": {\n    \"type\": \"state_space\",\n    \"A\": ["
  for (i = 0; i < order; ++i) {
    printf "%s[", i ? ", " : ""
    for (j = 0; j < order; ++j) printf "%s%.17g", j ? ", " : "", i == j ? -1 / tau[i] : 0
    printf "]"
  }
  printf "],\n    \"B\": ["
  for (i = 0; i < order; ++i) printf "%s[1]", i ? ", " : ""
  printf "],\n    \"C\": [["
  for (i = 0; i < order; ++i) printf "%s%.17g", i ? ", " : "", g / (order * tau[i])
  printf "]]\n  },\n"
  printf "  \"interconnection\": {\"feedback_sign\": -1},\n"
  printf "  \"run\": [\n    {\"task\": \"analyze\"},\n"
  # Psi is smooth (gradient solver); r_R is not (derivative-free solver).
  printf "    {\"task\": \"realize\", \"objectives\": [\"psi\"], \"solvers\": [\"nlopt:lbfgs\"], \"starts\": 0},\n"
  printf "    {\"task\": \"realize\", \"objectives\": [\"rs\"], \"solvers\": [\"nlopt:bobyqa\"], \"starts\": 0}\n  ]\n}\n"
}'
