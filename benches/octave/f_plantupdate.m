% Listing B.10: plant update (the generative process). The listing names
% the output x_dot but assigns xdot; the output is named xdot here.
function [xdot,y] = f_plantupdate(x,u,A,B,C,w,z)

xdot = A*x + B*u + w;
y = C*x + z;
