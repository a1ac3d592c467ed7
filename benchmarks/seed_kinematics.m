% seed_kinematics.m: a benchmark baseline, not part of SHCT (nothing of the project
% calls it; Octave is not a dependency of its build, tests or README commands).
%
% Our own port to Octave of the seed's script VI "Cinematica Casco", the
% pseudo-inverse route (SSD §1.6, eq. 19-29; SPEC §3, §4), written to time what a user
% of the seed's MATLAB scripts waits for, against `shct kinematics`
% (benchmarks/seed_octave_benchmark.cc runs both on the same trial and prints the
% ratio). Vectorised over frames, as the seed's script is: every frame in one product.
%
%   [w*; a0 - g] = pinv(M) S^-1 (V - O),  M = [K N'],  K rows = vec(n_i r_i')'  (eq. 25)
%   wdot = axialvect(W)                                                          (eq. 26)
%   O = V_S - S M [0; -g]  (rest trial, helmet upright: -g = (0, 0, g0))         (eq. 27)
%   w = inv(S_g N_g') (V_g - O_g),  O_g = mean of the rest trial's gyros   (eq. 28, 29)
%
% Inputs (variables set by the caller before `run`, or the defaults below):
%   cal_file    the helmet's clusters A and G as `shct save-cluster --mat` writes them
%               (records/calibration_mat.h: A.Svers, A.Smod, A.pacc1, A.channel, G.S,
%               G.channel, gravity_mm_s2)
%   rest_file   the rest trial, .mat: one column vector per channel (t, acc_*, gyro_*)
%   trial_file  the test trial, same layout
%   out_file    written: t, wdot, a, w (Nf x 1, Nf x 3 each), -v6 (uncompressed)
% Prints "octave_seconds <s>": load to save, without Octave's own start-up.

if ~exist('cal_file', 'var'), cal_file = 'helmet.mat'; end
if ~exist('rest_file', 'var'), rest_file = 'rest.mat'; end
if ~exist('trial_file', 'var'), trial_file = 'trial.mat'; end
if ~exist('out_file', 'var'), out_file = 'K_octave.mat'; end

tic;
load(cal_file);                 % A, G, gravity_mm_s2
rest = load(rest_file);
trial = load(trial_file);

nacc = numel(A.Smod);
ngyr = size(G.S, 1);
N = A.Svers';                   % 3 x n, unit axes
R = A.pacc1';                   % 3 x n, positions (mm)
S = diag(A.Smod);               % n x n sensitivities

% K: row i = vec(n_i r_i') row-major (eq. 21): [n1 r1, n1 r2, n1 r3, n2 r1, ...].
K = zeros(nacc, 9);
for i = 1:nacc
  k = N(:, i) * R(:, i)';
  K(i, :) = reshape(k', 1, 9);
end
M = [K N'];                     % n x 12 (eq. 24)

% Voltages, channels x frames.
Vrest = zeros(nacc, numel(rest.t));
V = zeros(nacc, numel(trial.t));
for i = 1:nacc
  name = A.channel{i};
  Vrest(i, :) = rest.(name)';
  V(i, :) = trial.(name)';
end
Vgrest = zeros(ngyr, numel(rest.t));
Vg = zeros(ngyr, numel(trial.t));
for j = 1:ngyr
  name = G.channel{j};
  Vgrest(j, :) = rest.(name)';
  Vg(j, :) = trial.(name)';
end

% Offsets from the rest trial (eq. 27, 29).
O = mean(Vrest, 2) - S * M * [zeros(9, 1); 0; 0; gravity_mm_s2];
Og = mean(Vgrest, 2);

% Eq. 25-28 on every frame at once.
X = pinv(M) * (S \ (V - O));    % 12 x Nf: w* (row-major W), then a0 - g
wdot = 0.5 * [X(8, :) - X(6, :); X(3, :) - X(7, :); X(4, :) - X(2, :)]';
a = X(10:12, :)';
w = (inv(G.S) * (Vg - Og))';
t = trial.t(:);

save('-v6', out_file, 't', 'wdot', 'a', 'w');
printf('octave_seconds %.4f\n', toc);
