## uh60_fminunc.m -- the fminunc-style peer of keel's UH-60 min-Psi search (docs/benchmarks.md):
## the same loop, the same objective log Psi_total(T) (unit eigenvalue weights, additive
## perturbations of every entry of X = [Dc Cc; Bc Ac]), the same start T = I, but as a MATLAB /
## Octave user writes it: a full eigendecomposition per evaluation and the gradient by finite
## differences (fminunc's default). Prints the optimum, the evaluations and the median time of 5
## runs. Run beside `keel_bench_kernel --benchmark_filter=Uh60Search` on the same machine:
##   octave --no-gui -q benchmarks/octave/uh60_fminunc.m
1;

function f = log_psi(x, P, K)
  T = reshape(x, 3, 3);
  Ac = T \ K.A * T;  Bc = T \ K.B;  Cc = K.C * T;  Dc = K.D;
  ## keel's loop: the controller output is added to the plant input (u = +K(s) y).
  Acl = [P.A + P.B * Dc * P.C, P.B * Cc; Bc * P.C, Ac];
  M1 = blkdiag(P.B, eye(3));  M2 = blkdiag(P.C, eye(3));
  [V, L] = eig(Acl);
  Y = inv(V);                          # rows: left eigenvectors with y_k' v_k = 1
  psi = 0;
  for k = 1:rows(Acl)
    u = Y(k, :) * M1;  w = M2 * V(:, k);   # d lambda_k / d X = u.' * w.'
    psi += norm(u)^2 * norm(w)^2;
  endfor
  f = log(psi);
endfunction

P.A = [-0.06, 0, -32.283; 0.04100302011710278, -3.1, 0; 0, 1, 0];
P.B = [27.387382607253347; -47.24; 0];
P.C = [0, 0, 1];
K.A = [-100, -2500, 0; 1, 0, 0; 0, 1, 0];  K.B = [1; 0; 0];
K.C = [625, 2500, 2500];  K.D = 0;
x0 = reshape(eye(3), 9, 1);
opts = optimset("TolFun", 1e-10, "TolX", 1e-10, "MaxIter", 1000, "MaxFunEvals", 100000);
times = zeros(1, 5);
for r = 1:5
  tic;
  [x, fval, info, out] = fminunc(@(x) log_psi(x, P, K), x0, opts);
  times(r) = toc;
endfor
printf("fminunc: Psi_total %.6g at the optimum (start %.6g), exit flag %d, %d iterations, %d function evaluations, median %.4f s of 5 runs\n",
       exp(fval), exp(log_psi(x0, P, K)), info, out.iterations, out.funcCount, median(times));
