% Listing B.11: agent update (belief and action derivatives).
function [mudot,udot] = f_agentupdate(mu,y_,A_,C_,D,G_,xi,Pi_w_,Pi_z_,...
    alpha_mu, alpha_u)

mudot = D*mu-...
    alpha_mu*( (D-A_)'*Pi_w_*(D*mu-A_*mu-xi) -C_'*Pi_z_*(y_-C_*mu) );

udot = -alpha_u*G_'*Pi_z_*(y_-C_*mu);
