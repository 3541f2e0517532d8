% Listing B.2: generalised precision matrix.
function Pi_ = f_precision(s,sigma,p)

pp = p+1; % embedding order raised by one, for convenience

k = 0:2:2*p; % order of the required autocorrelation derivatives
rho(1+k) = cumprod(1-k)./(sqrt(2).*s).^k; % rho^(k)(0)

S = zeros(pp,pp); % preallocation of the temporal variance matrix
for r = 1:pp % One row for every embedding order
    S(r,:) = rho(r:r+p); % assembly of the temporal variance matrix
    rho = -rho; % minus signs change every row
end

Pi_ = kron(inv(S),inv(diag(sigma.^2))); % generalised covariance matrix
