% Listing B.9, the gp = 0 branch (the on-line scenario): noise, the
% simulation loop, the MSE and the free energy. The listing's figures are
% left out (the Rust run is timed with --no-plots). Slips fixed: the
% listing calls f_finitendiffmat for f_finitediffmat, and returns
% outputs = y, a variable it never defines, for y_.
function [states,beliefs,inputs,outputs,F] = f_sim(par)

A = par.genproc{1};
B = par.genproc{2};
C = par.genproc{3};

xref = par.init{1};
x0 = par.init{2};
u0 = par.init{3};

sigma_w = par.noise{1,1};
s_w = par.noise{1,2};
seed_w = par.noise{1,3};
sigma_z = par.noise{2,1};
s_z = par.noise{2,2};
seed_z = par.noise{2,3};

o = par.taylor{2};

p = par.agent{1};
alpha_mu = par.agent{2};
alpha_u = par.agent{3};

dt = par.time{1};
T = par.time{2};

time = 0:dt:T; %s

N = length(time);
n = size(A,1);
l = size(B,2);
q = size(C,1);
pp = p+1;

mu0 = zeros(n*pp,1);
mu0(1:n) = x0;

muref = zeros(n*pp,1); muref(1:n) = xref;
D = kron(triu(ones(pp),1)-triu(ones(pp),2),eye(n));
A_ = kron(eye(pp),A);
xi = D*muref-A_*muref;

w = f_colourednoise(sigma_w,s_w,dt,T,seed_w); % Process noise
z = f_colourednoise(sigma_z,s_z,dt,T,seed_z); % Observation noise

x = zeros(n,N); x(:,1) = x0;
yv = [];
Ey = f_finitediffmat(dt,p,o,q,'b');
ns = size(Ey,2);
u_ = zeros(l*pp,N); u_(1:length(u0),1) = u0;
mu = zeros(n*pp,N); mu(1:length(mu0),1) = mu0;
y_ = zeros(q*pp,N);

maxsystemsizer = 0; % To prevent unnecessary calculations later
for i = 1:N
    [xdot,y_(1:q,i)] = ...
        f_plantupdate(x(:,i),u_(1:l,i),A,B,C,w(:,i),z(:,i));
    if i ~= N; x(:,i+1) = x(:,i)+xdot*dt; end % Skip x(N+1)
    pmax = min(max(0,i-o),p); ppmax = pmax+1;
    if length(yv) < ns
        yv = [yv; y_(1:q,i)];
        Ey = f_finitediffmat(dt,pmax,o,q,'b'); % the listing: ppmax
    else
        yv = [yv(q+1:end); y_(1:q,i)];
    end
    y_(1:ppmax*q,i) = Ey*yv;
    if length(yv) <= ns && ~maxsystemsizer
        A_ = kron(eye(ppmax),A);
        C_ = kron(eye(ppmax),C);
        G_ = f_genforwardmodel(A,B,C,zeros(q,1),pmax);
        D = kron(triu(ones(ppmax),1)-triu(ones(ppmax),2),eye(n));
        xi = D*muref(1:n*ppmax)-A_*muref(1:n*ppmax);
        Pi_w_ = f_precision(s_w,sigma_w,pmax);
        Pi_z_ = f_precision(s_z,sigma_z,pmax);
        if length(yv) == ns; maxsystemsizer = 1; end
    end
    [mudot,udot] = f_agentupdate(mu(1:ppmax*n,i),...
        y_(1:ppmax*q,i),A_,C_,D,G_,xi,Pi_w_,Pi_z_,...
        alpha_mu,alpha_u);
    if i ~= N
        mu(1:ppmax*n,i+1) = mu(1:ppmax*n,i)+mudot*dt;
        u_(1:ppmax*l,i+1) = u_(1:ppmax*l,i)+udot*dt;
    end
end

MSE_mu_x = sum(mu(1:n,:)-x,2).^2;
disp('MSE \mu and x: ');
disp(MSE_mu_x(1:n));
F = f_freeenergy(mu,y_,A_,C_,D,xi,Pi_w_,Pi_z_);

states = x;
beliefs = mu;
inputs = u_;
outputs = y_;
