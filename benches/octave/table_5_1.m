% Listing B.8 with the parameters of thesis table 5.1 and gp = 0 (the
% on-line scenario of figure 5.4): runs f_sim once and prints x at t = 5 s.
A = -1; B = 1; C = 1;
xref = 2; x0 = 0; u0 = 0;
sigma_w = 0.05; s_w = 0.1; sigma_z = 0.05; s_z = 0.1;
seed_w = 4; seed_z = 6;
diffmethod = 'b'; o = 1;
p = 3; alpha_mu = 0.2; alpha_u = 0.1;
dt = 0.001; T = 5;

par.genproc = {A,B,C,0};
par.init = {xref, x0, u0};
par.noise = {sigma_w, s_w, seed_w; sigma_z, s_z, seed_z};
par.taylor = {diffmethod, o};
par.agent = {p, alpha_mu, alpha_u};
par.time = {dt, T};

[states, beliefs, inputs, outputs, F] = f_sim(par);
printf('x(T) = %.6f, u(T) = %.6f, mean x over t >= 1 s = %.6f\n', ...
    states(end), inputs(1,end), mean(states(1001:end)));
