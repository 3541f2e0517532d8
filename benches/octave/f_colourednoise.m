% Listing B.1: coloured noise generator (Gaussian-filtered white noise).
function w = f_colourednoise(sigma,s,dt,T,varargin)

if nargin > 4 && ~isempty(varargin{1})
    rand('seed',varargin{1}); randn('seed',varargin{1}); % Matlab: rng(seed)
end

n = length(sigma);
N = length(0:dt:T);

omega = sigma' .* randn(n,N); % compute the white noise signal

tau = -T:dt:T; % width of the filter
h = sqrt(dt/(s*sqrt(pi))).*exp(-(tau).^2./(2*s^2)); % Gaussian filter

w = zeros(n,max(length(h)-N+1,0)); % preallocate w
for i = 1:n % Convolve
    w(i,:) = conv(h,omega(i,:),'valid');
end
