% Time octave-control lqr/place on a 4x4 cart-pendulum. Run: octave-cli -q measure.m
pkg load control
A = [0 1 0 0; 0 -0.1 -1.1772 0.0; 0 0 0 1; 0 0.1 25.8984 0];
B = [0; 1; 0; -1];
Q = diag([10 1 10 1]); R = 0.1;
p = [-2 -3 -1+2i -1-2i];
printf("octave %s, control %s\n", version(), pkg("describe", "control"){1}.version);
N = 200; REP = 7;
names = {"lqr", "place", "care"};
fns = {@() lqr(A,B,Q,R), @() place(A,B,p), @() care(A,B,Q,R)};
for k = 1:numel(fns)
  f = fns{k}; f();  % warm-up
  t = zeros(1, REP);
  for r = 1:REP
    tic; for i = 1:N, f(); end; t(r) = toc / N * 1e6;
  end
  printf("%-8s median %9.2f us/call (min %.2f, max %.2f)\n", names{k}, median(t), min(t), max(t));
end
[K, S, e] = lqr(A, B, Q, R);
printf("lqr K = "); printf("%.17g ", K); printf("\n");
printf("lqr S (rows) =\n"); for i = 1:4, printf("  %.17g %.17g %.17g %.17g\n", S(i,:)); end
printf("lqr e = "); disp(e.');
Kp = place(A, B, p);
printf("place K = "); printf("%.17g ", Kp); printf("\n");
printf("eig(A-B*Kp) = "); disp(eig(A - B*Kp).');
