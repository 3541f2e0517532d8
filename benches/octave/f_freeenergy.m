% Listing B.12: free energy. The listing's argument D_ is used as D in its
% body; the argument is named D here.
function F = f_freeenergy(mu_,y_,A_,C_,D,xi_,Pi_w_,Pi_z_)

F = zeros(1,size(mu_,2));
for i = 1:size(mu_,2)
    eps_mu_ = (D-A_)*mu_(:,i)-xi_;
    eps_y_ = y_(:,i) - C_*mu_(:,i);
    F(i) = 1/2*(eps_mu_'*Pi_w_*eps_mu_ + eps_y_'*Pi_z_*eps_y_);
end
