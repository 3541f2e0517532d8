% Listing B.7: generalised forward model G_.
function G_ = f_genforwardmodel(A,B,C,D,p)

l = size(B,2);
q = size(C,1);

pp = p+1;

G_ = zeros(q*pp,l*pp);
Garray = zeros(q,l*pp);

for i = 1:pp
    Garray(:,(i-1)*l+1:i*l) = -C*A^(-i)*B + D;
end

for i = 1:pp
    G_((i-1)*q+1:i*q, (i-1)*l+1:end) = Garray(:,1:end-(i-1)*l);
end
